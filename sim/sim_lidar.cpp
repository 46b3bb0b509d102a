#include "sim/sim_lidar.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace terrascope::sim {

Eigen::Vector3d laser_direction(double azimuth_deg, double elevation_deg) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  const double a = azimuth_deg * kDeg;
  const double e = elevation_deg * kDeg;
  return {std::cos(e) * std::cos(a), -std::cos(e) * std::sin(a), std::sin(e)};
}

SimFiring fire(const World& world, const Eigen::Isometry3d& T_world_lidar, std::uint16_t azimuth_cdeg,
               std::int64_t stamp_ns) {
  SimFiring f;
  f.stamp_ns = stamp_ns;
  f.azimuth_cdeg = azimuth_cdeg;
  const double az = azimuth_cdeg * 0.01;
  for (std::size_t l = 0; l < hdl32e::kLasers; ++l) {
    const Eigen::Vector3d dir = T_world_lidar.linear() * laser_direction(az, hdl32e::kVerticalAnglesDeg[l]);
    const auto hit = world.cast(T_world_lidar.translation(), dir, hdl32e::kMinRange_m, hdl32e::kMaxRange_m);
    if (!hit) continue;
    const long d = std::lround(hit->range_m / 0.002);
    if (d <= 0 || d > 65535) continue;
    f.distance_2mm[l] = static_cast<std::uint16_t>(d);
    const double incidence = std::abs(hit->normal.dot(dir));
    const double i = 255.0 * static_cast<double>(reflectance(hit->material)) * (0.25 + 0.75 * incidence);
    f.intensity[l] = static_cast<std::uint8_t>(std::clamp(std::lround(i), 0L, 255L));
    f.label[l] = semantic_label(hit->material);
    f.true_point_m[l] = hit->point_m.cast<float>();
  }
  return f;
}

}  // namespace terrascope::sim
