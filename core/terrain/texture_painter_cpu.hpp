#pragma once
// The CPU reference of the texture mapping (core/terrain/texture_job.hpp states it), texel rows split
// over a worker pool.

#include <memory>

#include "core/terrain/texture_job.hpp"
#include "core/base/worker_pool.hpp"

namespace terrascope {

class CpuTexturePainter final : public TexturePainter {
 public:
  explicit CpuTexturePainter(int threads = 0);  // ≤ 0: one per hardware thread
  std::size_t paint(const TextureJob& job, std::span<std::uint32_t> texels) override;
  const char* name() const override { return "cpu"; }
  int threads() const { return pool_.threads(); }

 private:
  WorkerPool pool_;
};

// The texel's point on the node mesh (node-local metres) and its upward unit normal, and the
// three grid vertices of its triangle; false where the texel is not on the mesh. Exposed for
// tests and for the evaluation of texture accuracy.
struct TexelSurface {
  std::array<float, 3> p{};
  std::array<float, 3> n{};
  std::array<int, 3> vertices{};  // indices into TextureJob::heights
};
bool texel_surface(const TextureJob& job, int tx, int ty, TexelSurface& out);

}  // namespace terrascope
