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

namespace terrascope {
namespace {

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

}  // namespace

GroundSegmenter::GroundSegmenter(GroundSegmentationConfig config) : config_(config) {
  if (config_.patch_cells <= 0 || kNodeCells % config_.patch_cells != 0) {
    throw ConfigError("ground segmentation: patch_cells must divide " + std::to_string(kNodeCells));
  }
  if (!(config_.voxel_size_m > 0.0)) throw ConfigError("ground segmentation: voxel_size_m must be positive");
}

std::vector<VoxelClass> GroundSegmenter::classify(std::span<const NewVoxel> voxels,
                                                  const Eigen::Vector3d& sensor_world_m, const GroundMesh* mdb,
                                                  SegmentationStats* stats) {
  std::vector<VoxelClass> out(voxels.size(), VoxelClass::kNonground);
  SegmentationStats local;
  if (!voxels.empty()) {
    if (config_.method == GroundMethod::kGlobalHistogram) {
      classify_global(voxels, sensor_world_m, out);
    } else {
      classify_local(voxels, sensor_world_m, mdb, out, local);
    }
  }
  local.ground = static_cast<std::size_t>(std::count(out.begin(), out.end(), VoxelClass::kGround));
  local.nonground = out.size() - local.ground;
  if (stats != nullptr) *stats = local;
  return out;
}

void GroundSegmenter::classify_global(std::span<const NewVoxel> voxels, const Eigen::Vector3d& sensor_world_m,
                                      std::vector<VoxelClass>& out) const {
  const double mu = config_.voxel_size_m;
  std::int32_t lo = std::numeric_limits<std::int32_t>::max();
  std::int32_t hi = std::numeric_limits<std::int32_t>::min();
  for (const NewVoxel& v : voxels) {
    lo = std::min(lo, v.key.z);
    hi = std::max(hi, v.key.z);
  }
  std::vector<std::uint32_t> hist(static_cast<std::size_t>(hi - lo + 1), 0);
  for (const NewVoxel& v : voxels) ++hist[static_cast<std::size_t>(v.key.z - lo)];

  // The peak: the fullest layer at least min_sensor_clearance below the sensor.
  const auto top = static_cast<std::int32_t>(std::floor((sensor_world_m.z() - config_.min_sensor_clearance_m) / mu));
  const std::int32_t last = std::min(hi, top) - lo;
  if (last < 0) return;  // nothing below the sensor: no ground in this batch
  std::int32_t peak = 0;
  for (std::int32_t b = 1; b <= last; ++b) {
    if (hist[static_cast<std::size_t>(b)] > hist[static_cast<std::size_t>(peak)]) peak = b;
  }
  const double floor_count = config_.peak_fraction * hist[static_cast<std::size_t>(peak)];
  std::int32_t r0 = peak, r1 = peak;
  while (r0 > 0 && hist[static_cast<std::size_t>(r0 - 1)] >= floor_count) --r0;
  while (r1 + 1 < static_cast<std::int32_t>(hist.size()) && hist[static_cast<std::size_t>(r1 + 1)] >= floor_count) ++r1;
  const auto margin = static_cast<std::int32_t>(std::lround(config_.global_margin_m / mu));
  const std::int32_t z0 = lo + r0 - margin, z1 = lo + r1 + margin;
  for (std::size_t i = 0; i < voxels.size(); ++i) {
    if (voxels[i].key.z >= z0 && voxels[i].key.z <= z1) out[i] = VoxelClass::kGround;
  }
}

void GroundSegmenter::classify_local(std::span<const NewVoxel> voxels, const Eigen::Vector3d& sensor_world_m,
                                     const GroundMesh* mdb, std::vector<VoxelClass>& out, SegmentationStats& stats) {
  const double mu = config_.voxel_size_m;
  const std::int32_t P = config_.patch_cells;
  const int shift = std::countr_zero(static_cast<unsigned>(P));             // P divides 128: a power of two
  const auto patch = [shift](std::int32_t cell) { return cell >> shift; };  // floor division
  const double patch_m = P * mu;
  const double max_slope = std::tan(config_.max_slope_deg * std::numbers::pi / 180.0);

  // 1. Bucket the voxels by patch (counting sort over the batch's patch bounding box, with a
  //    one-patch ring so every patch with voxels has all eight neighbours in the grid).
  std::int32_t px0 = std::numeric_limits<std::int32_t>::max(), py0 = px0;
  std::int32_t px1 = std::numeric_limits<std::int32_t>::min(), py1 = px1;
  for (const NewVoxel& v : voxels) {
    const std::int32_t px = patch(v.key.x), py = patch(v.key.y);
    px0 = std::min(px0, px), px1 = std::max(px1, px);
    py0 = std::min(py0, py), py1 = std::max(py1, py);
  }
  --px0, --py0, ++px1, ++py1;
  const std::int64_t gw = std::int64_t{px1} - px0 + 1, gh = std::int64_t{py1} - py0 + 1;
  if (gw * gh > 4'000'000) {
    // A batch spread over more than ~3 km: not one robot's sensing window. Fall back.
    classify_global(voxels, sensor_world_m, out);
    return;
  }
  const auto cells = static_cast<std::size_t>(gw * gh);
  auto patch_of = [&](const NewVoxel& v) {
    return static_cast<std::size_t>((patch(v.key.y) - py0) * gw + (patch(v.key.x) - px0));
  };
  patch_begin_.assign(cells + 1, 0);
  for (const NewVoxel& v : voxels) ++patch_begin_[patch_of(v) + 1];
  for (std::size_t i = 1; i <= cells; ++i) patch_begin_[i] += patch_begin_[i - 1];
  // The voxels in patch order, packed (the passes below stream through them), and where each
  // came from.
  order_.resize(voxels.size());
  sorted_.resize(voxels.size());
  {
    std::vector<std::uint32_t> fill(patch_begin_.begin(), patch_begin_.end() - 1);
    for (std::size_t i = 0; i < voxels.size(); ++i) {
      const NewVoxel& v = voxels[i];
      const std::uint32_t j = fill[patch_of(v)]++;
      order_[j] = static_cast<std::uint32_t>(i);
      sorted_[j] = {v.x_m, v.y_m, v.z_m, v.key.z};
    }
  }
  auto centre = [&](std::int64_t gx, std::int64_t gy) {
    return Eigen::Vector2d((static_cast<double>(gx + px0) + 0.5) * patch_m,
                           (static_cast<double>(gy + py0) + 0.5) * patch_m);
  };

  // 2. The MDB's ground in a patch: a plane through its measured vertices, refitted once
  //    without the vertices far from the first fit.
  std::vector<Patch> patches(cells);
  const bool sums_per_patch = P == kBlockCells;  // a patch is one MDB block
  auto fit_mdb = [&](std::int64_t gx, std::int64_t gy) -> std::optional<Plane> {
    const CellKey c0{static_cast<std::int32_t>((gx + px0) * P), static_cast<std::int32_t>((gy + py0) * P)};
    const GroundNode* node = mdb->find(node_of(c0));
    if (node == nullptr) return std::optional<Plane>{};
    if (sums_per_patch) {
      // The MDB keeps the sums of each 16 × 16 block: the patch's plane without touching its cells.
      const int bx = (c0.x & (kNodeCells - 1)) / kBlockCells, by = (c0.y & (kNodeCells - 1)) / kBlockCells;
      const PlaneFit fit = PlaneFit::from(node->block_sums[static_cast<std::size_t>(by * kBlocksPerSide + bx)]);
      if (fit.count() < config_.min_mdb_cells) return std::optional<Plane>{};
      return fit.solve(kRidge, max_slope);
    }
    const Eigen::Vector2d ctr = centre(gx, gy);
    std::optional<Plane> plane;
    for (int pass = 0; pass < 2; ++pass) {
      PlaneFit fit;
      for (std::int32_t y = 0; y < P; y += kMdbStride) {
        for (std::int32_t x = 0; x < P; x += kMdbStride) {
          const CellKey c{c0.x + x, c0.y + y};
          const int cell = cell_index_in_node(c);
          if (!node->measured(cell)) continue;
          const float h = node->height_m[static_cast<std::size_t>(cell)];
          const double dx = (c.x + 0.5) * mu - ctr.x(), dy = (c.y + 0.5) * mu - ctr.y();
          if (plane && std::abs(static_cast<double>(h) - plane->at(dx, dy)) > 0.15) continue;
          fit.add(dx, dy, h);
        }
      }
      if (fit.count() * kMdbStride * kMdbStride < config_.min_mdb_cells) return std::optional<Plane>{};
      plane = fit.solve(kRidge, max_slope);
      if (!plane) return std::optional<Plane>{};
    }
    return plane;
  };
  auto mdb_surface = [&](std::int64_t gx, std::int64_t gy) -> const std::optional<Plane>& {
    Patch& p = patches[static_cast<std::size_t>(gy * gw + gx)];
    if (p.visited || mdb == nullptr) return p.surface;
    p.visited = true;
    p.surface = fit_mdb(gx, gy);
    p.trusted = p.surface.has_value();
    return p.surface;
  };

  // 3. Each patch with voxels: the lowest supported layer seeds a plane fit to the voxels
  //    just above it; the MDB's surface wins unless the batch sees ground clearly below it.
  const auto support = static_cast<std::uint32_t>(config_.min_support);
  std::vector<std::uint32_t> hist;
  std::vector<std::int64_t> with_voxels;
  for (std::int64_t gy = 0; gy < gh; ++gy) {
    for (std::int64_t gx = 0; gx < gw; ++gx) {
      const auto pi = static_cast<std::size_t>(gy * gw + gx);
      const std::uint32_t b0 = patch_begin_[pi], b1 = patch_begin_[pi + 1];
      if (b0 == b1) continue;
      with_voxels.push_back(static_cast<std::int64_t>(pi));
      std::int32_t zmin = std::numeric_limits<std::int32_t>::max();
      for (std::uint32_t j = b0; j < b1; ++j) zmin = std::min(zmin, sorted_[j].key_z);
      hist.assign(66, 0);
      for (std::uint32_t j = b0; j < b1; ++j) {
        const std::int32_t b = sorted_[j].key_z - zmin;
        if (b < 64) ++hist[static_cast<std::size_t>(b)];
      }
      std::int32_t seed = 0;
      while (seed < 64 && hist[static_cast<std::size_t>(seed)] + hist[static_cast<std::size_t>(seed) + 1] < support)
        ++seed;
      const bool supported = seed < 64;
      if (!supported) seed = 0;  // a sparse patch: its lowest voxel, left to the continuity test
      const double band_top = (zmin + seed) * mu + config_.fit_band_m;
      const double band_bottom = (zmin + seed) * mu;
      const Eigen::Vector2d ctr = centre(gx, gy);
      // Where the MDB has ground here, it is the surface unless this batch's lowest layer
      // lies clearly below it (then the batch's own plane decides, below).
      const std::optional<Plane>& from_mdb = mdb_surface(gx, gy);
      if (from_mdb) {
        double lowest = std::numeric_limits<double>::infinity();
        for (std::uint32_t j = b0; j < b1; ++j) {
          const Eigen::Vector3d v = position(sorted_[j]);
          if (v.z() > band_top) continue;
          lowest = std::min(lowest, v.z() - from_mdb->at(v.x() - ctr.x(), v.y() - ctr.y()));
        }
        if (!(lowest < -config_.max_step_m)) {
          ++stats.patches_from_mdb;
          continue;
        }
      }
      PlaneFit fit;
      for (std::uint32_t j = b0; j < b1; ++j) {
        const Eigen::Vector3d v = position(sorted_[j]);
        if (v.z() < band_bottom || v.z() > band_top) continue;
        fit.add(v.x() - ctr.x(), v.y() - ctr.y(), v.z());
      }
      const int fitted = fit.count();
      std::optional<Plane> own = fit.solve(kRidge, max_slope);
      if (!own) own = Plane{band_bottom + mu * 0.5, 0.0, 0.0};
      // Refit to the voxels near the first plane: on a slope the first band only holds the
      // patch's low side, the refit follows the slope across the whole patch.
      for (int pass = 0; pass < config_.refit_passes; ++pass) {
        PlaneFit refit;
        for (std::uint32_t j = b0; j < b1; ++j) {
          const Eigen::Vector3d v = position(sorted_[j]);
          const double r = v.z() - own->at(v.x() - ctr.x(), v.y() - ctr.y());
          if (r < -config_.refit_below_m || r > config_.refit_above_m) continue;
          refit.add(v.x() - ctr.x(), v.y() - ctr.y(), v.z());
        }
        const std::optional<Plane> better = refit.solve(kRidge, max_slope);
        if (!better) break;
        own = better;
      }

      Patch& p = patches[pi];
      if (from_mdb && !(own->a < from_mdb->a - config_.max_step_m)) {
        ++stats.patches_from_mdb;
      } else {
        p.surface = own;
        p.trusted = false;
        p.weak = !supported || fitted < config_.min_support * 2;
      }
    }
  }
  stats.patches = with_voxels.size();

  // 4. Continuity: a patch of this batch whose surface stands more than max_step above a
  //    neighbour's where they meet takes that neighbour's surface (a car roof or a canopy
  //    seen without the ground under it). A sparse neighbour counts only with a second
  //    lower neighbour; a patch corrected in this sweep is no reference until the next, so a
  //    wrong plane cannot run along a row. Two sweeps let a correction travel one more patch.
  for (int sweep = 0; sweep < 2; ++sweep) {
    for (const std::int64_t pi : with_voxels) {
      Patch& p = patches[static_cast<std::size_t>(pi)];
      if (p.trusted) continue;
      const std::int64_t gx = pi % gw, gy = pi / gw;
      std::optional<Plane> best;  // the neighbour this patch rises most above
      double best_rise = 0.0;
      bool best_weak = false;
      int lower = 0;  // neighbours this patch rises above by more than the step
      for (std::int64_t ny = gy - 1; ny <= gy + 1; ++ny) {
        for (std::int64_t nx = gx - 1; nx <= gx + 1; ++nx) {
          if (nx == gx && ny == gy) continue;
          const Patch& n = patches[static_cast<std::size_t>(ny * gw + nx)];
          if (n.replaced_in == sweep) continue;  // no chains within a sweep: one patch per sweep
          const std::optional<Plane>& s = n.surface ? n.surface : mdb_surface(nx, ny);
          if (!s) continue;
          // Compare the two surfaces where the patches meet (halfway between the centres),
          // so neither plane is extrapolated further than half a patch.
          const double dx = static_cast<double>(gx - nx) * patch_m, dy = static_cast<double>(gy - ny) * patch_m;
          const double rise = p.surface->at(-dx / 2, -dy / 2) - s->at(dx / 2, dy / 2);
          if (rise > config_.max_step_m) ++lower;
          if (!best || rise > best_rise) {
            best = Plane{s->at(dx, dy), s->b, s->c};
            best_rise = rise;
            best_weak = n.weak;
          }
        }
      }
      // A sparse neighbour's plane may be anything (one stray return under the road): it is
      // followed only when another neighbour agrees that this patch stands too high.
      if (best && best_rise > config_.max_step_m && (!best_weak || lower >= 2)) {
        p.surface = best;
        p.replaced_in = sweep;
        ++stats.patches_replaced;
      }
    }
  }

  // 5. Classify against the patch surface.
  for (const std::int64_t pi : with_voxels) {
    const Patch& p = patches[static_cast<std::size_t>(pi)];
    const std::int64_t gx = pi % gw, gy = pi / gw;
    const Eigen::Vector2d ctr = centre(gx, gy);
    for (std::uint32_t j = patch_begin_[static_cast<std::size_t>(pi)];
         j < patch_begin_[static_cast<std::size_t>(pi) + 1]; ++j) {
      const Eigen::Vector3d v = position(sorted_[j]);
      if (v.z() <= p.surface->at(v.x() - ctr.x(), v.y() - ctr.y()) + config_.above_surface_m) {
        out[order_[j]] = VoxelClass::kGround;
      }
    }
  }
}

}  // namespace terrascope
