#pragma once
// The simulated GPS/IMU: the true pose at a fixed rate with Gaussian noise, and optional
// glitches — position jumps, dropouts, attitude spikes — on a schedule that is a pure function
// of the seed (so any time can be asked for in any order).

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "core/geometry/geodesy.hpp"
#include "core/geometry/nav_sample.hpp"

namespace terrascope::sim {

// What the simulated robot navigates with: a GPS/IMU (the whole pose at rate_hz), a GPS receiver
// alone giving $GPRMC fixes (horizontal position with gnss_sigma_m of noise, the course over
// ground while moving, no altitude or attitude, at gnss_rate_hz), or nothing.
enum class NavKind : std::uint8_t { kIns, kGprmc, kNone };

struct NavSimConfig {
  NavKind kind = NavKind::kIns;
  double rate_hz = 100.0;  // the INS's
  double gnss_rate_hz = 1.0;
  double gnss_sigma_m = 2.0;
  double course_sigma_rad = 0.01;  // of a fix's course
  double position_sigma_m = 0.02;   // horizontal, per axis
  double altitude_sigma_m = 0.04;
  double attitude_sigma_rad = 0.0005;
  double jumps_per_min = 0.0;      // GPS position jumps of `jump_m` lasting 1–3 s
  double dropouts_per_min = 0.0;   // no samples for 0.5–2 s
  double spikes_per_min = 0.0;     // an attitude error of 5–20° for 0.1–0.3 s
  double jump_m = 6.0;
  std::uint64_t seed = 1;
};

enum class NavGlitchKind : std::uint8_t { kJump, kDropout, kAttitudeSpike };

struct NavGlitch {
  NavGlitchKind kind;
  std::int64_t begin_ns;
  std::int64_t end_ns;
};

class NavSimulator {
 public:
  NavSimulator(NavSimConfig config, const LocalTangentPlane& world, std::int64_t start_ns);

  // Sample times are start + k / rate.
  std::int64_t sample_time_ns(std::int64_t k) const;
  std::int64_t sample_index_at_or_after(std::int64_t t_ns) const;
  // The sample measured at sample_time_ns(k) of a vehicle whose true pose is T_world_imu and
  // velocity (ENU) `velocity_mps`; nothing during a dropout, nothing ever with kNone. A $GPRMC
  // fix (kGprmc) takes its course from the velocity.
  std::optional<NavSample> measure(std::int64_t k, const Eigen::Isometry3d& T_world_imu,
                                   const Eigen::Vector3d& velocity_mps = Eigen::Vector3d::Zero()) const;
  // The glitches that overlap [begin, end).
  std::vector<NavGlitch> glitches_between(std::int64_t begin_ns, std::int64_t end_ns) const;

 private:
  std::optional<NavGlitch> glitch_in_second(std::int64_t second, NavGlitchKind kind) const;
  std::optional<NavSample> measure_fix(std::int64_t k, std::int64_t t, const Eigen::Isometry3d& T_world_imu,
                                       const Eigen::Vector3d& velocity_mps) const;

  NavSimConfig config_;
  LocalTangentPlane world_;
  std::int64_t start_ns_;
  std::int64_t period_ns_;
};

}  // namespace terrascope::sim
