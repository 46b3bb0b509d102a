#pragma once
// Which painter the texture stage uses (`--texture cpu|gl|auto|off`): the GL compute shader when
// a headless GL ≥ 4.3 context on a real GPU can be had, the CPU reference otherwise, or none
// (the color mesh only) (docs/architecture.md §5).

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "core/terrain/texture_job.hpp"

namespace terrascope::gpu {

enum class TextureBackend : std::uint8_t { kCpu, kGl, kAuto, kOff };

// The names the command lines take: cpu, gl, auto, off.
const std::map<std::string, TextureBackend>& texture_backend_names();
std::optional<TextureBackend> parse_texture_backend(std::string_view name);

// Mesa's software rasterisers (llvmpipe, softpipe, swrast) and SwiftShader, by renderer string.
bool is_software_renderer(std::string_view renderer);

// A painter factory for PipelineConfig::make_painter (it runs on the texture thread); empty for
// kOff (no texture stage). kGl throws GpuError when no GL painter can be made. kAuto makes the GL painter on a hardware
// renderer, else the CPU painter — saying why, once, through `log` (no GL 4.3 context, or only
// a software renderer, which is slower than the CPU painter).
std::function<std::unique_ptr<TexturePainter>()> texture_painter_factory(
    TextureBackend backend, std::function<void(const std::string&)> log = {});

}  // namespace terrascope::gpu
