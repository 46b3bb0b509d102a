#include "sim/nav_sim.hpp"

#include <cmath>
#include <numbers>

#include "core/geometry/pose.hpp"

namespace terrascope::sim {
namespace {

constexpr std::int64_t kSecondNs = 1'000'000'000;

std::uint64_t mix(std::uint64_t a, std::uint64_t b) {
  std::uint64_t z = a * 0x9E3779B97F4A7C15ULL + b + 0x632BE59BD9B4E019ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double unit(std::uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

// Standard normal from two hashes (Box–Muller): portable and random-access.
double gaussian(std::uint64_t seed, std::uint64_t k, std::uint64_t channel) {
  const double u1 = std::max(unit(mix(mix(seed, k), 2 * channel)), 1e-300);
  const double u2 = unit(mix(mix(seed, k), 2 * channel + 1));
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
}

}  // namespace

NavSimulator::NavSimulator(NavSimConfig config, const LocalTangentPlane& world, std::int64_t start_ns)
    : config_(config),
      world_(world),
      start_ns_(start_ns),
      period_ns_(std::llround(1e9 / (config.kind == NavKind::kGprmc ? config.gnss_rate_hz : config.rate_hz))) {}

std::int64_t NavSimulator::sample_time_ns(std::int64_t k) const { return start_ns_ + k * period_ns_; }

std::int64_t NavSimulator::sample_index_at_or_after(std::int64_t t_ns) const {
  const std::int64_t d = t_ns - start_ns_;
  return d <= 0 ? 0 : (d + period_ns_ - 1) / period_ns_;
}

std::optional<NavGlitch> NavSimulator::glitch_in_second(std::int64_t second, NavGlitchKind kind) const {
  const double rate = kind == NavGlitchKind::kJump      ? config_.jumps_per_min
                      : kind == NavGlitchKind::kDropout ? config_.dropouts_per_min
                                                        : config_.spikes_per_min;
  if (rate <= 0.0 || second < 0) return std::nullopt;
  const std::uint64_t h = mix(mix(config_.seed ^ 0xA5A5ULL, static_cast<std::uint64_t>(second)), static_cast<std::uint64_t>(kind));
  if (unit(h) >= rate / 60.0) return std::nullopt;
  const double duration_s = kind == NavGlitchKind::kJump      ? 1.0 + 2.0 * unit(mix(h, 1))
                            : kind == NavGlitchKind::kDropout ? 0.5 + 1.5 * unit(mix(h, 1))
                                                              : 0.1 + 0.2 * unit(mix(h, 1));
  const std::int64_t begin = start_ns_ + second * kSecondNs + static_cast<std::int64_t>(unit(mix(h, 2)) * 1e9);
  return NavGlitch{kind, begin, begin + static_cast<std::int64_t>(duration_s * 1e9)};
}

std::vector<NavGlitch> NavSimulator::glitches_between(std::int64_t begin_ns, std::int64_t end_ns) const {
  std::vector<NavGlitch> out;
  // A glitch lasts at most 3 s, so it starts at most 3 s before `begin`.
  const std::int64_t first = (begin_ns - start_ns_) / kSecondNs - 4;
  const std::int64_t last = (end_ns - start_ns_) / kSecondNs + 1;
  for (std::int64_t s = first; s <= last; ++s) {
    for (const auto kind : {NavGlitchKind::kJump, NavGlitchKind::kDropout, NavGlitchKind::kAttitudeSpike}) {
      if (auto g = glitch_in_second(s, kind); g && g->end_ns > begin_ns && g->begin_ns < end_ns) out.push_back(*g);
    }
  }
  return out;
}

std::optional<NavSample> NavSimulator::measure(std::int64_t k, const Eigen::Isometry3d& T_world_imu,
                                               const Eigen::Vector3d& velocity_mps) const {
  if (config_.kind == NavKind::kNone) return std::nullopt;
  const std::int64_t t = sample_time_ns(k);
  if (config_.kind == NavKind::kGprmc) return measure_fix(k, t, T_world_imu, velocity_mps);
  Eigen::Vector3d p = T_world_imu.translation();
  Eigen::Vector3d rpy = oxts_from_attitude(T_world_imu.linear());
  const auto uk = static_cast<std::uint64_t>(k);
  p += Eigen::Vector3d(gaussian(config_.seed, uk, 0) * config_.position_sigma_m,
                       gaussian(config_.seed, uk, 1) * config_.position_sigma_m,
                       gaussian(config_.seed, uk, 2) * config_.altitude_sigma_m);
  for (int i = 0; i < 3; ++i) rpy[i] += gaussian(config_.seed, uk, 3 + static_cast<std::uint64_t>(i)) * config_.attitude_sigma_rad;

  for (const NavGlitch& g : glitches_between(t, t + 1)) {
    if (g.kind == NavGlitchKind::kDropout) return std::nullopt;
    const std::uint64_t h = mix(config_.seed, static_cast<std::uint64_t>(g.begin_ns));
    if (g.kind == NavGlitchKind::kJump) {
      const double a = 2.0 * std::numbers::pi * unit(h);
      p += config_.jump_m * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
    } else {
      rpy.z() += (5.0 + 15.0 * unit(h)) * std::numbers::pi / 180.0 * (unit(mix(h, 3)) < 0.5 ? -1.0 : 1.0);
    }
  }

  Eigen::Isometry3d measured = Eigen::Isometry3d::Identity();
  measured.linear() = attitude_from_oxts(rpy.x(), rpy.y(), rpy.z());
  measured.translation() = p;
  NavSample n = nav_from_pose(t, measured, world_);
  n.pos_accuracy_m = config_.position_sigma_m;
  n.num_satellites = 11;
  n.position_mode = 5;
  return n;
}

std::optional<NavSample> NavSimulator::measure_fix(std::int64_t k, std::int64_t t, const Eigen::Isometry3d& T_world_imu,
                                                   const Eigen::Vector3d& velocity_mps) const {
  const auto uk = static_cast<std::uint64_t>(k);
  Eigen::Vector3d p = T_world_imu.translation();
  p.x() += gaussian(config_.seed, uk, 0) * config_.gnss_sigma_m;
  p.y() += gaussian(config_.seed, uk, 1) * config_.gnss_sigma_m;
  for (const NavGlitch& g : glitches_between(t, t + 1)) {
    if (g.kind == NavGlitchKind::kDropout) return std::nullopt;
    if (g.kind == NavGlitchKind::kJump) {
      const double a = 2.0 * std::numbers::pi * unit(mix(config_.seed, static_cast<std::uint64_t>(g.begin_ns)));
      p += config_.jump_m * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
    }
  }
  const Geodetic g = world_.to_geodetic(p);
  NavSample n;
  n.stamp_ns = t;
  n.lat_deg = g.lat_deg;
  n.lon_deg = g.lon_deg;
  n.content = nav_content::kHorizontal | nav_content::kVelocity;
  n.vel_east_mps = velocity_mps.x();
  n.vel_north_mps = velocity_mps.y();
  const double speed = velocity_mps.head<2>().norm();
  if (speed >= 0.5) {
    // The course over ground, as a heading in OXTS's convention (0 = east, counter-clockwise).
    n.yaw_rad = std::atan2(velocity_mps.y(), velocity_mps.x()) + gaussian(config_.seed, uk, 6) * config_.course_sigma_rad;
    n.content |= nav_content::kCourse;
  }
  n.num_satellites = 8;
  n.position_mode = 1;
  return n;
}

}  // namespace terrascope::sim
