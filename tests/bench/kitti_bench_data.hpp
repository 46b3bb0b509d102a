#pragma once
// The KITTI sample loaded once for the benchmarks: every sweep's points and T_world_lidar.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/sensors/sensor_batch.hpp"

namespace terrascope::bench {

struct Sweep {
  std::int64_t stamp_ns = 0;
  std::vector<LidarPoint> points;
  Eigen::Isometry3d T_world_lidar = Eigen::Isometry3d::Identity();
};

struct KittiBenchData {
  std::vector<Sweep> sweeps;
  std::size_t total_points = 0;
};

// Loaded on first use from TERRASCOPE_KITTI_DRIVE or ../shared/data; nothing when absent.
const KittiBenchData* kitti_bench_data();
std::string kitti_bench_data_path();

}  // namespace terrascope::bench
