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

}  // namespace terrascope
