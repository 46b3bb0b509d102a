#include "tests/support/synthetic_drive.hpp"

#include <cmath>
#include <numbers>

#include "core/sensors/lidar_model.hpp"
#include "core/geometry/pose.hpp"

namespace terrascope {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;
constexpr std::int64_t kSweepNs = 100'000'000;  // one rotation at 10 Hz

// The loop: east along y = 0 for kStraight, a left half-circle of radius kRadius about
// (kStraight, kRadius), west along y = 2·kRadius, a left half-circle about (0, kRadius).
constexpr double kStraight = 40.0;
constexpr double kRadius = 12.0;

struct RoutePoint {
  double x, y, heading;
};

RoutePoint route_at(double s) {
  const double arc = kPi * kRadius;
  const double loop = 2.0 * kStraight + 2.0 * arc;
  s = std::fmod(s, loop);
  if (s < 0) s += loop;
  if (s < kStraight) return {s, 0.0, 0.0};
  s -= kStraight;
  if (s < arc) {
    const double a = s / kRadius;  // angle swept
    return {kStraight + kRadius * std::sin(a), kRadius - kRadius * std::cos(a), a};
  }
  s -= arc;
  if (s < kStraight) return {kStraight - s, 2.0 * kRadius, kPi};
  s -= kStraight;
  const double a = s / kRadius;
  return {-kRadius * std::sin(a), kRadius + kRadius * std::cos(a), kPi + a};
}

// A mounting with a lever arm and a few degrees of rotation on every axis, so that a wrong or
// un-inverted extrinsic shows in the map.
Eigen::Isometry3d default_T_imu_lidar() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = attitude_from_oxts(1.0 * kDeg, -1.5 * kDeg, 2.0 * kDeg);
  T.translation() = Eigen::Vector3d(0.45, -0.10, 1.55);
  return T;
}

}  // namespace

SyntheticDrive::SyntheticDrive(SyntheticDriveConfig config)
    : config_(config), world_(config.anchor) {
  auto rig = std::make_shared<RigCalibration>();
  rig->T_imu_lidar = default_T_imu_lidar();
  rig_ = std::move(rig);
}

std::size_t SyntheticDrive::size() const {
  return static_cast<std::size_t>(std::max(0.0, std::floor(config_.duration_s * 10.0 + 1e-9)));
}

std::int64_t SyntheticDrive::stamp_ns(std::size_t i) const {
  return config_.start_stamp_ns + static_cast<std::int64_t>(i) * kSweepNs;
}

double SyntheticDrive::loop_length_m() const { return 2.0 * kStraight + 2.0 * kPi * kRadius; }

Eigen::Isometry3d SyntheticDrive::T_world_imu(std::int64_t stamp_ns) const {
  const double t = static_cast<double>(stamp_ns - config_.start_stamp_ns) * 1e-9;
  const RoutePoint r = route_at(config_.speed_mps * t);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = attitude_on_ground(scene_.ground_normal(r.x, r.y), r.heading);
  T.translation() = Eigen::Vector3d(r.x, r.y, scene_.ground_height_m(r.x, r.y) + config_.imu_height_m);
  return T;
}

NavSample SyntheticDrive::nav_at(std::int64_t stamp_ns) const {
  NavSample n = nav_from_pose(stamp_ns, T_world_imu(stamp_ns), world_);
  n.pos_accuracy_m = 0.02;
  n.num_satellites = 12;
  n.position_mode = 5;
  return n;
}

SensorBatch SyntheticDrive::read(std::size_t i) {
  SensorBatch batch;
  batch.index = i;
  batch.stamp_ns = stamp_ns(i);
  batch.rig = rig_;
  batch.lidar.stamp_ns = batch.stamp_ns;

  // Noise is seeded per sweep, so random access returns the same sweep every time.
  std::mt19937_64 rng(config_.seed * 0x9E3779B97F4A7C15ULL + i);
  std::normal_distribution<double> noise(0.0, config_.range_noise_m);

  const auto firings = static_cast<int>(std::lround(0.1 / hdl32e::kFiringPeriod_s));
  const double az_step = 2.0 * kPi / firings;
  std::array<Eigen::Vector3d, hdl32e::kLasers> beam_dirs{};
  batch.lidar.points.reserve(static_cast<std::size_t>(firings) * hdl32e::kLasers);
  batch.lidar.firings.reserve(static_cast<std::size_t>(firings));
  for (int f = 0; f < firings; ++f) {
    const std::int64_t t = batch.stamp_ns + static_cast<std::int64_t>(f * hdl32e::kFiringPeriod_s * 1e9);
    const Eigen::Isometry3d T_world_lidar = T_world_imu(t) * rig_->T_imu_lidar;
    const Eigen::Isometry3d T_lidar_world = T_world_lidar.inverse();
    const double az = -f * az_step;  // the head spins clockwise seen from above
    for (int l = 0; l < hdl32e::kLasers; ++l) {
      const double el = hdl32e::kVerticalAnglesDeg[static_cast<std::size_t>(l)] * kDeg;
      beam_dirs[static_cast<std::size_t>(l)] =
          Eigen::Vector3d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    }
    const auto begin = static_cast<std::uint32_t>(batch.lidar.points.size());
    for (const Eigen::Vector3d& dir_lidar : beam_dirs) {
      const Eigen::Vector3d dir_world = T_world_lidar.linear() * dir_lidar;
      const auto hit = scene_.cast(T_world_lidar.translation(), dir_world, hdl32e::kMinRange_m, hdl32e::kMaxRange_m);
      if (!hit) continue;
      const double range = hit->range_m + (config_.range_noise_m > 0 ? noise(rng) : 0.0);
      const Eigen::Vector3d p = (T_lidar_world * hit->point_m).normalized() * range;
      const double incidence = std::abs(hit->normal.dot(dir_world));
      batch.lidar.points.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()),
                                    static_cast<float>(static_cast<double>(hit->reflectance) * (0.3 + 0.7 * incidence))});
    }
    const auto end = static_cast<std::uint32_t>(batch.lidar.points.size());
    if (end > begin) batch.lidar.firings.push_back({t, begin, end});
  }

  // Navigation samples covering the sweep, one period beyond each end.
  const auto nav_period = static_cast<std::int64_t>(1e9 / config_.nav_rate_hz);
  const std::int64_t first = (batch.stamp_ns - config_.start_stamp_ns) / nav_period - 1;
  const std::int64_t last = (batch.stamp_ns + kSweepNs - config_.start_stamp_ns) / nav_period + 1;
  for (std::int64_t k = std::max<std::int64_t>(first, 0); k <= last; ++k) {
    batch.nav.push_back(nav_at(config_.start_stamp_ns + k * nav_period));
  }
  return batch;
}

}  // namespace terrascope
