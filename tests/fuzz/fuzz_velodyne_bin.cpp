// Fuzz target: a velodyne_points .bin file, then registered into a small flag map.
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "core/terrain/flag_map.hpp"
#include "core/logs/kitti_raw_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  terrascope::Diagnostics diag;
  const auto points =
      terrascope::parse_velodyne_bin(std::as_bytes(std::span(data, size)), "fuzz.bin", diag);
  terrascope::FlagMapConfig config;
  config.half_extent_x = 64;
  config.half_extent_y = 64;
  config.half_extent_z = 32;
  config.shift_distance_xy_m = 3.2;
  config.shift_distance_z_m = 1.6;
  static terrascope::FlagMap map(config);
  std::vector<terrascope::NewVoxel> out;
  map.insert(points, Eigen::Isometry3d::Identity(), 0, out);
  if (!points.empty()) map.maybe_shift({points[0].x_m, points[0].y_m, points[0].z_m});
  return 0;
}
