// GroundSegmenter's local-histogram method (GroundMethod::kLocalHistogram): the batch's voxels
// in patches, each patch's ground surface from the MDB or its own plane, continuity sweeps
// between patches, then the classes. The global method and the configuration are in
// ground_segmentation.cpp.

#include "core/terrain/ground_segmentation.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <string>

#include "core/base/error.hpp"
#include "core/terrain/ground_patches.hpp"

namespace terrascope {

using namespace ground_patches;  // NOLINT(google-build-using-namespace): this file's own helpers

// classify_local() over one batch: its patch grid, each patch's surface, and the segmenter's
// scratch holding the batch's voxels in patch order.
class GroundSegmenter::LocalPass {
 public:
  LocalPass(GroundSegmenter& segmenter, const PatchGrid& grid, const GroundMesh* mdb)
      : config_(segmenter.config_),
        grid_(grid),
        mdb_(mdb),
        mu_(config_.voxel_size_m),
        max_slope_(std::tan(config_.max_slope_deg * std::numbers::pi / 180.0)),
        order_(segmenter.order_),
        sorted_(segmenter.sorted_),
        patch_begin_(segmenter.patch_begin_),
        patches_(grid.cells()) {}

  void sort_into_patches(std::span<const NewVoxel> voxels);    // step 1
  void fit_surfaces(SegmentationStats& stats);                 // step 3 (with step 2)
  void continuity_sweep(int sweep, SegmentationStats& stats);  // step 4
  void classify(std::vector<VoxelClass>& out) const;           // step 5

 private:
  struct Seed {
    std::int32_t layer;  // the lowest layer with support (or the lowest layer)
    bool supported;
  };
  struct OwnSurface {
    Plane plane;
    int fitted;  // voxels in the seed band
  };
  struct Neighbour {  // the neighbour a patch rises most above
    std::optional<Plane> surface;  // its surface around the patch's centre
    double rise = 0.0;
    bool weak = false;
    int lower = 0;  // neighbours the patch rises above by more than the step
  };

  std::span<const PackedVoxel> voxels_in(std::size_t pi) const {
    return std::span<const PackedVoxel>(sorted_).subspan(patch_begin_[pi], patch_begin_[pi + 1] - patch_begin_[pi]);
  }
  const std::optional<Plane>& mdb_surface(std::int64_t gx, std::int64_t gy);
  std::optional<Plane> fit_mdb(std::int64_t gx, std::int64_t gy) const;
  std::optional<Plane> fit_mdb_cells(const GroundNode& node, CellKey c0, const Eigen::Vector2d& ctr) const;
  void fit_surface(std::int64_t gx, std::int64_t gy, SegmentationStats& stats);
  Seed seed_layer(std::span<const PackedVoxel> voxels);
  OwnSurface own_surface(std::span<const PackedVoxel> voxels, const Eigen::Vector2d& ctr, double band_bottom,
                         double band_top) const;
  Neighbour highest_rise(std::int64_t gx, std::int64_t gy, int sweep);

  const GroundSegmentationConfig& config_;
  const PatchGrid grid_;
  const GroundMesh* mdb_;
  const double mu_;
  const double max_slope_;
  std::vector<std::uint32_t>& order_;
  std::vector<PackedVoxel>& sorted_;
  std::vector<std::uint32_t>& patch_begin_;
  std::vector<Patch> patches_;
  std::vector<std::int64_t> with_voxels_;
  std::vector<std::uint32_t> hist_;
};

void GroundSegmenter::LocalPass::sort_into_patches(std::span<const NewVoxel> voxels) {
  const std::size_t cells = grid_.cells();
  patch_begin_.assign(cells + 1, 0);
  for (const NewVoxel& v : voxels) ++patch_begin_[grid_.index_of(v) + 1];
  for (std::size_t i = 1; i <= cells; ++i) patch_begin_[i] += patch_begin_[i - 1];
  // The voxels in patch order, packed (the passes below stream through them), and where each
  // came from.
  order_.resize(voxels.size());
  sorted_.resize(voxels.size());
  std::vector<std::uint32_t> fill(patch_begin_.begin(), patch_begin_.end() - 1);
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    const NewVoxel& v = voxels[i];
    const std::uint32_t j = fill[grid_.index_of(v)]++;
    order_[j] = static_cast<std::uint32_t>(i);
    sorted_[j] = {v.x_m, v.y_m, v.z_m, v.key.z};
  }
}

// Step 2: the MDB's surface of a patch, looked up once.
const std::optional<Plane>& GroundSegmenter::LocalPass::mdb_surface(std::int64_t gx, std::int64_t gy) {
  Patch& p = patches_[grid_.index(gx, gy)];
  if (p.visited || mdb_ == nullptr) return p.surface;
  p.visited = true;
  p.surface = fit_mdb(gx, gy);
  p.trusted = p.surface.has_value();
  return p.surface;
}

std::optional<Plane> GroundSegmenter::LocalPass::fit_mdb(std::int64_t gx, std::int64_t gy) const {
  const CellKey c0 = grid_.origin_cell(gx, gy);
  const GroundNode* node = mdb_->find(node_of(c0));
  if (node == nullptr) return std::optional<Plane>{};
  if (grid_.cells_per_patch == kBlockCells) {
    // A patch is one MDB block, and the MDB keeps the sums of each 16 × 16 block: the patch's
    // plane without touching its cells.
    const int bx = (c0.x & (kNodeCells - 1)) / kBlockCells, by = (c0.y & (kNodeCells - 1)) / kBlockCells;
    const PlaneFit fit = PlaneFit::from(node->block_sums[static_cast<std::size_t>(by * kBlocksPerSide + bx)]);
    if (fit.count() < config_.min_mdb_cells) return std::optional<Plane>{};
    return fit.solve(kRidge, max_slope_);
  }
  return fit_mdb_cells(*node, c0, grid_.centre(gx, gy));
}

// A plane through every kMdbStride-th measured vertex of the patch from `c0`, refitted once
// without the vertices far from the first fit.
std::optional<Plane> GroundSegmenter::LocalPass::fit_mdb_cells(const GroundNode& node, CellKey c0,
                                                               const Eigen::Vector2d& ctr) const {
  const std::int32_t P = grid_.cells_per_patch;
  std::optional<Plane> plane;
  for (int pass = 0; pass < 2; ++pass) {
    PlaneFit fit;
    for (std::int32_t y = 0; y < P; y += kMdbStride) {
      for (std::int32_t x = 0; x < P; x += kMdbStride) {
        const CellKey c{c0.x + x, c0.y + y};
        const int cell = cell_index_in_node(c);
        if (!node.measured(cell)) continue;
        const float h = node.height_m[static_cast<std::size_t>(cell)];
        const double dx = (c.x + 0.5) * mu_ - ctr.x(), dy = (c.y + 0.5) * mu_ - ctr.y();
        if (plane && std::abs(static_cast<double>(h) - plane->at(dx, dy)) > 0.15) continue;
        fit.add(dx, dy, h);
      }
    }
    if (fit.count() * kMdbStride * kMdbStride < config_.min_mdb_cells) return std::optional<Plane>{};
    plane = fit.solve(kRidge, max_slope_);
    if (!plane) return std::optional<Plane>{};
  }
  return plane;
}

void GroundSegmenter::LocalPass::fit_surfaces(SegmentationStats& stats) {
  for (std::int64_t gy = 0; gy < grid_.gh; ++gy) {
    for (std::int64_t gx = 0; gx < grid_.gw; ++gx) {
      const std::size_t pi = grid_.index(gx, gy);
      if (patch_begin_[pi] == patch_begin_[pi + 1]) continue;
      with_voxels_.push_back(static_cast<std::int64_t>(pi));
      fit_surface(gx, gy, stats);
    }
  }
  stats.patches = with_voxels_.size();
}

// Step 3 for one patch with voxels.
void GroundSegmenter::LocalPass::fit_surface(std::int64_t gx, std::int64_t gy, SegmentationStats& stats) {
  const std::size_t pi = grid_.index(gx, gy);
  const std::span<const PackedVoxel> voxels = voxels_in(pi);
  const Seed seed = seed_layer(voxels);
  const double band_top = seed.layer * mu_ + config_.fit_band_m;
  const double band_bottom = seed.layer * mu_;
  const Eigen::Vector2d ctr = grid_.centre(gx, gy);
  // Where the MDB has ground here, it is the surface unless this batch's lowest layer
  // lies clearly below it (then the batch's own plane decides, below).
  const std::optional<Plane>& from_mdb = mdb_surface(gx, gy);
  if (from_mdb) {
    double lowest = std::numeric_limits<double>::infinity();
    for (const PackedVoxel& pv : voxels) {
      const Eigen::Vector3d v = position(pv);
      if (v.z() > band_top) continue;
      lowest = std::min(lowest, v.z() - from_mdb->at(v.x() - ctr.x(), v.y() - ctr.y()));
    }
    if (!(lowest < -config_.max_step_m)) {
      ++stats.patches_from_mdb;
      return;
    }
  }
  const OwnSurface own = own_surface(voxels, ctr, band_bottom, band_top);
  if (from_mdb && !(own.plane.a < from_mdb->a - config_.max_step_m)) {
    ++stats.patches_from_mdb;
    return;
  }
  Patch& p = patches_[pi];
  p.surface = own.plane;
  p.trusted = false;
  p.weak = !seed.supported || own.fitted < config_.min_support * 2;
}

// The lowest layer of a patch's voxels that, with the layer above it, holds min_support voxels.
GroundSegmenter::LocalPass::Seed GroundSegmenter::LocalPass::seed_layer(std::span<const PackedVoxel> voxels) {
  std::int32_t zmin = std::numeric_limits<std::int32_t>::max();
  for (const PackedVoxel& v : voxels) zmin = std::min(zmin, v.key_z);
  hist_.assign(66, 0);
  for (const PackedVoxel& v : voxels) {
    const std::int32_t b = v.key_z - zmin;
    if (b < 64) ++hist_[static_cast<std::size_t>(b)];
  }
  const auto support = static_cast<std::uint32_t>(config_.min_support);
  std::int32_t seed = 0;
  while (seed < 64 && hist_[static_cast<std::size_t>(seed)] + hist_[static_cast<std::size_t>(seed) + 1] < support)
    ++seed;
  const bool supported = seed < 64;
  if (!supported) seed = 0;  // a sparse patch: its lowest voxel, left to the continuity test
  return {zmin + seed, supported};
}

// The patch's own plane: fit to the voxels of the seed band, then refit to the voxels near it
// (on a slope the first band only holds the patch's low side, the refit follows the slope
// across the whole patch).
GroundSegmenter::LocalPass::OwnSurface GroundSegmenter::LocalPass::own_surface(std::span<const PackedVoxel> voxels,
                                                                               const Eigen::Vector2d& ctr,
                                                                               double band_bottom,
                                                                               double band_top) const {
  PlaneFit fit;
  for (const PackedVoxel& pv : voxels) {
    const Eigen::Vector3d v = position(pv);
    if (v.z() < band_bottom || v.z() > band_top) continue;
    fit.add(v.x() - ctr.x(), v.y() - ctr.y(), v.z());
  }
  std::optional<Plane> own = fit.solve(kRidge, max_slope_);
  if (!own) own = Plane{band_bottom + mu_ * 0.5, 0.0, 0.0};
  for (int pass = 0; pass < config_.refit_passes; ++pass) {
    PlaneFit refit;
    for (const PackedVoxel& pv : voxels) {
      const Eigen::Vector3d v = position(pv);
      const double r = v.z() - own->at(v.x() - ctr.x(), v.y() - ctr.y());
      if (r < -config_.refit_below_m || r > config_.refit_above_m) continue;
      refit.add(v.x() - ctr.x(), v.y() - ctr.y(), v.z());
    }
    const std::optional<Plane> better = refit.solve(kRidge, max_slope_);
    if (!better) break;
    own = better;
  }
  return {*own, fit.count()};
}

void GroundSegmenter::LocalPass::continuity_sweep(int sweep, SegmentationStats& stats) {
  for (const std::int64_t pi : with_voxels_) {
    Patch& p = patches_[static_cast<std::size_t>(pi)];
    if (p.trusted) continue;
    const Neighbour best = highest_rise(pi % grid_.gw, pi / grid_.gw, sweep);
    // A sparse neighbour's plane may be anything (one stray return under the road): it is
    // followed only when another neighbour agrees that this patch stands too high.
    if (best.surface && best.rise > config_.max_step_m && (!best.weak || best.lower >= 2)) {
      p.surface = best.surface;
      p.replaced_in = sweep;
      ++stats.patches_replaced;
    }
  }
}

// The neighbour of patch (gx, gy) whose surface it rises most above where they meet.
GroundSegmenter::LocalPass::Neighbour GroundSegmenter::LocalPass::highest_rise(std::int64_t gx, std::int64_t gy,
                                                                               int sweep) {
  const Plane& own = *patches_[grid_.index(gx, gy)].surface;
  Neighbour best;
  for (std::int64_t ny = gy - 1; ny <= gy + 1; ++ny) {
    for (std::int64_t nx = gx - 1; nx <= gx + 1; ++nx) {
      if (nx == gx && ny == gy) continue;
      const Patch& n = patches_[grid_.index(nx, ny)];
      if (n.replaced_in == sweep) continue;  // no chains within a sweep: one patch per sweep
      const std::optional<Plane>& s = n.surface ? n.surface : mdb_surface(nx, ny);
      if (!s) continue;
      // Compare the two surfaces where the patches meet (halfway between the centres),
      // so neither plane is extrapolated further than half a patch.
      const double dx = static_cast<double>(gx - nx) * grid_.patch_m, dy = static_cast<double>(gy - ny) * grid_.patch_m;
      const double rise = own.at(-dx / 2, -dy / 2) - s->at(dx / 2, dy / 2);
      if (rise > config_.max_step_m) ++best.lower;
      if (!best.surface || rise > best.rise) {
        best.surface = Plane{s->at(dx, dy), s->b, s->c};
        best.rise = rise;
        best.weak = n.weak;
      }
    }
  }
  return best;
}

void GroundSegmenter::LocalPass::classify(std::vector<VoxelClass>& out) const {
  for (const std::int64_t pi : with_voxels_) {
    const Patch& p = patches_[static_cast<std::size_t>(pi)];
    const Eigen::Vector2d ctr = grid_.centre(pi % grid_.gw, pi / grid_.gw);
    for (std::uint32_t j = patch_begin_[static_cast<std::size_t>(pi)];
         j < patch_begin_[static_cast<std::size_t>(pi) + 1]; ++j) {
      const Eigen::Vector3d v = position(sorted_[j]);
      if (v.z() <= p.surface->at(v.x() - ctr.x(), v.y() - ctr.y()) + config_.above_surface_m) {
        out[order_[j]] = VoxelClass::kGround;
      }
    }
  }
}

void GroundSegmenter::classify_local(std::span<const NewVoxel> voxels, const Eigen::Vector3d& sensor_world_m,
                                     const GroundMesh* mdb, std::vector<VoxelClass>& out, SegmentationStats& stats) {
  const std::optional<PatchGrid> grid = patch_grid(voxels, config_.patch_cells, config_.voxel_size_m);
  if (!grid) {
    // A batch spread over more than ~3 km: not one robot's sensing window. Fall back.
    classify_global(voxels, sensor_world_m, out);
    return;
  }
  LocalPass pass(*this, *grid, mdb);
  // 1. Bucket the voxels by patch (counting sort over the batch's patch bounding box, with a
  //    one-patch ring so every patch with voxels has all eight neighbours in the grid).
  pass.sort_into_patches(voxels);
  // 2. The MDB's ground in a patch (looked up when a step first needs it): a plane through its
  //    measured vertices, refitted once without the vertices far from the first fit.
  // 3. Each patch with voxels: the lowest supported layer seeds a plane fit to the voxels
  //    just above it; the MDB's surface wins unless the batch sees ground clearly below it.
  pass.fit_surfaces(stats);
  // 4. Continuity: a patch of this batch whose surface stands more than max_step above a
  //    neighbour's where they meet takes that neighbour's surface (a car roof or a canopy
  //    seen without the ground under it). A sparse neighbour counts only with a second
  //    lower neighbour; a patch corrected in this sweep is no reference until the next, so a
  //    wrong plane cannot run along a row. Two sweeps let a correction travel one more patch.
  for (int sweep = 0; sweep < 2; ++sweep) pass.continuity_sweep(sweep, stats);
  // 5. Classify against the patch surface.
  pass.classify(out);
}

}  // namespace terrascope
