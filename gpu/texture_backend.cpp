#include "gpu/texture_backend.hpp"

#include "core/texture_painter_cpu.hpp"
#include "gpu/gl_texture_painter.hpp"

namespace terrascope::gpu {

std::optional<TextureBackend> parse_texture_backend(std::string_view name) {
  if (name == "cpu") return TextureBackend::kCpu;
  if (name == "gl") return TextureBackend::kGl;
  if (name == "auto") return TextureBackend::kAuto;
  return std::nullopt;
}

std::function<std::unique_ptr<TexturePainter>()> texture_painter_factory(
    TextureBackend backend, std::function<void(const std::string&)> log) {
  return [backend, log = std::move(log)]() -> std::unique_ptr<TexturePainter> {
    if (backend == TextureBackend::kCpu) return std::make_unique<CpuTexturePainter>();
    if (backend == TextureBackend::kGl) return GlTexturePainter::create();
    try {
      return GlTexturePainter::create();
    } catch (const GpuError& e) {
      if (log) log(std::string("texture: no GL compute (") + e.what() + "), painting on the CPU");
      return std::make_unique<CpuTexturePainter>();
    }
  };
}

}  // namespace terrascope::gpu
