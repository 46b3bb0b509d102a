#pragma once
// The GLSL compute twin of CpuTexturePainter (docs/architecture.md §5): one dispatch of
// resources/shaders/paint_node_texture.comp per job, one invocation per texel, implementing the
// mapping core/terrain/texture_job.hpp states. The painter owns a headless GL context made current on
// the thread that creates it, and is used on that thread only (the pipeline's texture thread
// creates it there): paint() from another thread throws GpuError. Destroy it on that thread
// too, or after it has ended, so its GL objects are freed with the context current.

#include <cstdint>
#include <memory>
#include <span>

#include "core/terrain/texture_job.hpp"
#include "gpu/headless_gl_context.hpp"

namespace terrascope::gpu {

class GlTexturePainter final : public TexturePainter {
 public:
  // Throws GpuError when no GL 4.3 context can be had or the shader does not build (with the
  // driver's log), so the caller can fall back to the CPU.
  static std::unique_ptr<GlTexturePainter> create();
  ~GlTexturePainter() override;
  GlTexturePainter(const GlTexturePainter&) = delete;
  GlTexturePainter& operator=(const GlTexturePainter&) = delete;

  // Validates like CpuTexturePainter (0 for a malformed job). Images are uploaded again only
  // when job.images->id changes (id 0 is never cached). Throws GpuError on a GL error.
  std::size_t paint(const TextureJob& job, std::span<std::uint32_t> texels) override;
  const char* name() const override { return "gl"; }
  GlInfo info() const;

 private:
  struct Impl;  // keeps GL types out of this header
  explicit GlTexturePainter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace terrascope::gpu
