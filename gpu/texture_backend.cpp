#include "gpu/texture_backend.hpp"

#include "core/terrain/texture_painter_cpu.hpp"
#include "gpu/gl_texture_painter.hpp"

namespace terrascope::gpu {

const std::map<std::string, TextureBackend>& texture_backend_names() {
  static const std::map<std::string, TextureBackend> names{
      {"cpu", TextureBackend::kCpu}, {"gl", TextureBackend::kGl}, {"auto", TextureBackend::kAuto}, {"off", TextureBackend::kOff}};
  return names;
}

std::optional<TextureBackend> parse_texture_backend(std::string_view name) {
  const auto& names = texture_backend_names();
  const auto it = names.find(std::string(name));
  if (it == names.end()) return std::nullopt;
  return it->second;
}

bool is_software_renderer(std::string_view renderer) {
  for (const std::string_view name : {"llvmpipe", "softpipe", "swrast", "SwiftShader"}) {
    if (renderer.find(name) != std::string_view::npos) return true;
  }
  return false;
}

std::function<std::unique_ptr<TexturePainter>()> texture_painter_factory(
    TextureBackend backend, std::function<void(const std::string&)> log) {
  if (backend == TextureBackend::kOff) return {};
  return [backend, log = std::move(log)]() -> std::unique_ptr<TexturePainter> {
    if (backend == TextureBackend::kCpu) return std::make_unique<CpuTexturePainter>();
    if (backend == TextureBackend::kGl) return GlTexturePainter::create();
    try {
      auto gl = GlTexturePainter::create();
      const std::string renderer = gl->info().renderer;
      if (!is_software_renderer(renderer)) return gl;
      // Mesa's software rasterisers run the shader on the same cores as the CPU painter and
      // are slower than it (README: 15.6 vs 8.4 ms a job on llvmpipe).
      if (log) log("texture: GL is a software renderer (" + renderer + "), painting on the CPU; --texture gl forces it");
    } catch (const GpuError& e) {
      if (log) log(std::string("texture: no GL compute (") + e.what() + "), painting on the CPU");
    }
    return std::make_unique<CpuTexturePainter>();
  };
}

}  // namespace terrascope::gpu
