#pragma once
// The local-histogram segmentation's patch geometry (core/terrain/ground_segmentation_local.cpp
// only): a patch's plane fit, its voxels and the batch's grid of patches.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/terrain/ground_segmentation.hpp"

namespace terrascope::ground_patches {


// z = a + b·dx + c·dy around a patch centre.
using Plane = GroundSegmenter::Plane;

// Least squares with a small ridge on the slopes, so that points along one LiDAR ring (a
// line) give a plane tilted only along that line instead of an arbitrary one.
class PlaneFit {
 public:
  void add(double dx, double dy, double z) {
    sx_ += dx, sy_ += dy, sz_ += z;
    sxx_ += dx * dx, sxy_ += dx * dy, syy_ += dy * dy;
    sxz_ += dx * z, syz_ += dy * z;
    ++n_;
  }
  static PlaneFit from(const PlaneSums& s) {
    PlaneFit f;
    f.sx_ = s.sx, f.sy_ = s.sy, f.sz_ = s.sz, f.sxx_ = s.sxx, f.sxy_ = s.sxy, f.syy_ = s.syy;
    f.sxz_ = s.sxz, f.syz_ = s.syz;
    f.n_ = static_cast<int>(s.n);
    return f;
  }
  int count() const { return n_; }
  std::optional<Plane> solve(double ridge, double max_slope) const {
    if (n_ == 0) return std::nullopt;
    // The symmetric 3×3 normal equations by Cramer's rule (cofactors of [n sx sy; sx sxx sxy; sy sxy syy]).
    const double n = n_, a = sxx_ + ridge, b = sxy_, c = syy_ + ridge;
    const double c00 = a * c - b * b, c01 = sy_ * b - sx_ * c, c02 = sx_ * b - sy_ * a;
    const double det = n * c00 + sx_ * c01 + sy_ * c02;
    if (!(std::abs(det) > 1e-12)) return std::nullopt;
    const double c11 = n * c - sy_ * sy_, c12 = sx_ * sy_ - n * b, c22 = n * a - sx_ * sx_;
    Plane p{(c00 * sz_ + c01 * sxz_ + c02 * syz_) / det, (c01 * sz_ + c11 * sxz_ + c12 * syz_) / det,
            (c02 * sz_ + c12 * sxz_ + c22 * syz_) / det};
    if (!std::isfinite(p.a) || !std::isfinite(p.b) || !std::isfinite(p.c)) return std::nullopt;
    if (p.b * p.b + p.c * p.c > max_slope * max_slope) return std::nullopt;
    return p;
  }

 private:
  double sx_ = 0, sy_ = 0, sz_ = 0, sxx_ = 0, sxy_ = 0, syy_ = 0, sxz_ = 0, syz_ = 0;
  int n_ = 0;
};

template <typename V>
Eigen::Vector3d position(const V& v) {
  return {static_cast<double>(v.x_m), static_cast<double>(v.y_m), static_cast<double>(v.z_m)};
}

constexpr int kMdbStride = 4;   // every 4th MDB cell per axis is plenty for a patch plane
constexpr double kRidge = 0.1;  // m²: like a few points 1 m away that say "level"

struct Patch {
  std::optional<Plane> surface;
  bool trusted = false;  // continues the MDB's ground
  bool weak = false;     // its own surface rests on too few voxels to judge its neighbours by
  int replaced_in = -1;  // the continuity sweep in which it took a neighbour's surface
  bool visited = false;  // MDB surface looked up
};

// The batch's patches: their bounding box with a one-patch ring, row by row.
struct PatchGrid {
  std::int32_t cells_per_patch;  // P: it divides 128, a power of two
  int shift;                     // log2 P
  double patch_m;
  std::int32_t px0, py0;  // the first patch
  std::int64_t gw, gh;    // patches per row, rows

  std::int32_t patch(std::int32_t cell) const { return cell >> shift; }  // floor division
  std::size_t cells() const { return static_cast<std::size_t>(gw * gh); }
  std::size_t index(std::int64_t gx, std::int64_t gy) const { return static_cast<std::size_t>(gy * gw + gx); }
  std::size_t index_of(const NewVoxel& v) const {
    return static_cast<std::size_t>((patch(v.key.y) - py0) * gw + (patch(v.key.x) - px0));
  }
  Eigen::Vector2d centre(std::int64_t gx, std::int64_t gy) const {
    return Eigen::Vector2d((static_cast<double>(gx + px0) + 0.5) * patch_m,
                           (static_cast<double>(gy + py0) + 0.5) * patch_m);
  }
  CellKey origin_cell(std::int64_t gx, std::int64_t gy) const {
    return {static_cast<std::int32_t>((gx + px0) * cells_per_patch),
            static_cast<std::int32_t>((gy + py0) * cells_per_patch)};
  }
};

// The grid over the patches of `voxels` (not empty), P cells to a patch side; nothing when it
// would exceed 4,000,000 patches.
inline std::optional<PatchGrid> patch_grid(std::span<const NewVoxel> voxels, std::int32_t P, double mu) {
  PatchGrid g{P, std::countr_zero(static_cast<unsigned>(P)), P * mu, 0, 0, 0, 0};
  std::int32_t px0 = std::numeric_limits<std::int32_t>::max(), py0 = px0;
  std::int32_t px1 = std::numeric_limits<std::int32_t>::min(), py1 = px1;
  for (const NewVoxel& v : voxels) {
    const std::int32_t px = g.patch(v.key.x), py = g.patch(v.key.y);
    px0 = std::min(px0, px), px1 = std::max(px1, px);
    py0 = std::min(py0, py), py1 = std::max(py1, py);
  }
  --px0, --py0, ++px1, ++py1;
  g.px0 = px0, g.py0 = py0;
  g.gw = std::int64_t{px1} - px0 + 1, g.gh = std::int64_t{py1} - py0 + 1;
  if (g.gw * g.gh > 4'000'000) return std::nullopt;
  return g;
}


}  // namespace terrascope::ground_patches
