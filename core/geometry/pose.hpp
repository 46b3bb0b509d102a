#pragma once
// Vehicle poses in the local ENU world frame (Eq. 1 of the paper, in 6-DoF form):
//   p_world = T_world_imu(t) · T_imu_lidar · p_lidar.

#include <cstdint>
#include <deque>
#include <optional>

#include <Eigen/Geometry>

#include "core/geometry/geodesy.hpp"
#include "core/geometry/nav_sample.hpp"

namespace terrascope {

// OXTS attitude (roll about x forward, pitch about y left, yaw about z up; KITTI's
// convention) as the rotation from the IMU frame into ENU: R = Rz(yaw) · Ry(pitch) · Rx(roll).
Eigen::Matrix3d attitude_from_oxts(double roll_rad, double pitch_rad, double yaw_rad);

// The inverse: roll, pitch, yaw of an IMU-to-ENU rotation (pitch in [−π/2, π/2]).
Eigen::Vector3d oxts_from_attitude(const Eigen::Matrix3d& R_world_imu);

// T_world_imu of one navigation sample.
Eigen::Isometry3d pose_from_nav(const NavSample& nav, const LocalTangentPlane& world);

// The inverse: the navigation sample (geodetic position, OXTS attitude) of T_world_imu.
NavSample nav_from_pose(std::int64_t stamp_ns, const Eigen::Isometry3d& T_world_imu, const LocalTangentPlane& world);

// The attitude of a vehicle standing on ground with unit normal `ground_normal`, heading
// `heading_rad` (0 = east): pitch from the slope ahead, roll from the slope to the left.
Eigen::Matrix3d attitude_on_ground(const Eigen::Vector3d& ground_normal, double heading_rad);

// Which part of the attitude Trajectory smooths: none, the tilt (roll and pitch: rotation about
// horizontal axes), or all of it (heading too).
enum class AttitudeSmoothing : std::uint8_t { kOff, kTilt, kFull };

struct TrajectoryConfig {
  // How far past the first or last sample pose_at() may extrapolate (constant velocity).
  std::int64_t max_extrapolation_ns = 150'000'000;
  // Two samples further apart than this are not interpolated between: a navigation dropout
  // leaves the firings in it without a pose (counted) instead of smearing them along a chord.
  std::int64_t max_interpolation_gap_ns = 300'000'000;
  // Samples older than this behind the newest are dropped, so memory stays bounded.
  std::int64_t keep_ns = 60'000'000'000;
  // Poses are smoothed by a local polynomial fit (order 1: linear, 2: quadratic) over the
  // samples within this of each one — positions, and attitudes in the tangent space at the
  // sample — where at least smoothing_min_samples fall in the window: a 100 Hz GPS/IMU's
  // sample-to-sample noise is averaged out (a quadratic follows the 1.9 m/s² of a corner
  // without lagging it), a 10 Hz INS solution (KITTI's OXTS, 11 samples a second) is already
  // smooth and left alone. The fit is centred where samples follow, one-sided at the newest end:
  // the pipeline holds a batch back until the navigation reaches past it (nav_lookahead_ns).
  std::int64_t smoothing_half_window_ns = 500'000'000;
  int smoothing_min_samples = 51;
  int smoothing_order = 2;
  // Attitudes too. A route's corners start with a step in yaw rate (0 → 0.48 rad/s on the
  // simulator), which any fit over the window rounds off — by 3/16·w·ω/2 ≈ 22 mrad at ±0.5 s,
  // 40 times the simulated IMU's 0.5 mrad of noise (1–2 m at 60 m on the sanity test's drive).
  // Heading is also the part of the attitude that matters least to the map (0.5 mrad moves a
  // point 15 m away by 7.5 mm across the view), while tilt moves it along a grazing view by
  // d/h times as much (×9 at 15 m for a camera 1.7 m up). So by default only the tilt is
  // smoothed: the rotation vectors' component about the world's vertical stays as measured.
  AttitudeSmoothing attitude_smoothing = AttitudeSmoothing::kTilt;
};

// Time-ordered T_world_imu samples, interpolated at any time (lerp + slerp).
class Trajectory {
 public:
  explicit Trajectory(TrajectoryConfig config = {}) : config_(config) {}

  // Appends a sample. Returns false (and keeps the trajectory unchanged) when its time does
  // not increase, or its pose is not finite.
  bool append(std::int64_t stamp_ns, const Eigen::Isometry3d& T_world_imu);

  std::optional<Eigen::Isometry3d> pose_at(std::int64_t stamp_ns) const;

  bool empty() const { return samples_.empty(); }
  std::size_t size() const { return samples_.size(); }
  std::int64_t first_stamp_ns() const { return samples_.front().stamp_ns; }
  std::int64_t last_stamp_ns() const { return samples_.back().stamp_ns; }

 private:
  struct Sample {
    std::int64_t stamp_ns;
    Eigen::Quaterniond q;   // smoothed
    Eigen::Quaterniond q_raw;
    Eigen::Vector3d t;      // smoothed
    Eigen::Vector3d t_raw;  // as appended
  };
  // The least-squares sums of a sample whose window is still open (the newest sample lies within
  // the half window after it): each new sample adds its term and the fit is solved again, so a
  // sample costs one pass over the window's older half and one term per newer sample (refitting
  // every open window at each sample was 5.9 ms of registration per sweep).
  struct OpenFit {
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();           // Σ p pᵀ, p = (1, τ, τ²)
    Eigen::Matrix<double, 3, 6> rhs = Eigen::Matrix<double, 3, 6>::Zero();  // Σ p (x, r)ᵀ
    int samples = 0;
  };
  void add_to_fit(OpenFit& fit, const Sample& of, const Sample& term) const;
  void solve_fit(const OpenFit& fit, Sample& s) const;
  void smooth_tail();
  static Eigen::Isometry3d blend(const Sample& a, const Sample& b, double s);

  TrajectoryConfig config_;
  std::deque<Sample> samples_;
  std::deque<OpenFit> open_;  // of the newest open_.size() samples
};

}  // namespace terrascope
