#pragma once
// The simulated Velodyne HDL-32E: one firing of its 32 lasers cast into the world, in the
// sensor's own units (0.01° azimuth, 2 mm distance, 8-bit intensity), with the ground truth
// of every return.

#include <array>
#include <cstdint>

#include <Eigen/Geometry>

#include "core/sensors/lidar_model.hpp"
#include "sim/world.hpp"

namespace terrascope::sim {

struct SimFiring {
  std::int64_t stamp_ns = 0;
  std::uint16_t azimuth_cdeg = 0;  // 0.01°, clockwise from forward
  std::array<std::uint16_t, hdl32e::kLasers> distance_2mm{};  // 0 = no return
  std::array<std::uint8_t, hdl32e::kLasers> intensity{};
  std::array<std::uint16_t, hdl32e::kLasers> label{};  // SemanticKITTI class of each return
  std::array<Eigen::Vector3f, hdl32e::kLasers> true_point_m{};  // world hit point
};

// The unit direction of a laser in the LiDAR frame (x forward, y left, z up) at azimuth α
// (clockwise) and elevation ω: (cos ω cos α, −cos ω sin α, sin ω).
Eigen::Vector3d laser_direction(double azimuth_deg, double elevation_deg);

// Casts the 32 lasers from T_world_lidar at `azimuth_cdeg`.
SimFiring fire(const World& world, const Eigen::Isometry3d& T_world_lidar, std::uint16_t azimuth_cdeg,
               std::int64_t stamp_ns);

}  // namespace terrascope::sim
