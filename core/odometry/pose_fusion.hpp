#pragma once
// LiDAR odometry fused with whatever else the source measures (docs/odometry.md): a
// sliding-window least-squares fit over the poses of the last `window_s` seconds, one node every
// `node_period_s` of sweeps, held together by
//   - the odometry between consecutive nodes, its uncertainty growing with the distance driven
//     (and much larger along a direction a degenerate sweep could not see),
//   - GNSS fixes (horizontal, and altitude where the fix has it) with their σ, each tied to the
//     node before it through the odometry between them, under a Cauchy kernel,
//   - attitude (an INS's or IMU's roll, pitch and heading; a GPS course as a weak heading),
//   - the oldest node's estimate when the one before it left the window (its marginal),
// solved by Gauss–Newton on SE(3). No loop closure. A fix far from where the window puts the
// robot (beyond `gate_sigmas` of the two uncertainties together) is a glitch: rejected and
// counted, as the pose sanity check rejects an INS's; a run of `resync_after` rejected fixes in
// a row is taken as the truth having moved (a resync), so a permanent offset does not leave
// the map on odometry alone forever.
//
// Poses are the LiDAR's, T_world_lidar, in the map's ENU frame; fixes are of the IMU (the
// navigation's own point), placed from the LiDAR through T_imu_lidar.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "core/odometry/se3.hpp"

namespace terrascope::odometry {

struct FusionConfig {
  double window_s = 30.0;
  double node_period_s = 0.5;
  // The odometry's uncertainty per metre driven (translation, and rotation in rad), and per
  // edge whatever the distance.
  double odometry_sigma_per_m = 0.01;
  double odometry_rotation_sigma_per_m = 0.0002;
  double odometry_sigma_floor_m = 0.02;
  double odometry_rotation_sigma_floor_rad = 0.001;
  // Along a degenerate sweep's weak direction the odometry knows this much per sweep.
  double degenerate_sigma_m = 0.5;
  double fix_sigma_floor_m = 0.3;  // a fix never counts as better than this
  double cauchy_sigmas = 2.0;      // the kernel's width, in σ of the fix
  double gate_sigmas = 5.0;
  int resync_after = 5;
  double course_sigma_rad = 0.1;   // a GPS course as the heading
  double course_min_speed_mps = 2.0;
  int iterations = 4;
  // Fixes and attitudes later than this after the newest sweep are refused.
  double max_ahead_s = 5.0;
};

struct GnssFix {
  std::int64_t stamp_ns = 0;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // ENU of the map; z only with altitude
  bool altitude = false;
  double sigma_h_m = 2.0;
  double sigma_v_m = 4.0;
};

struct AttitudeMeasurement {
  std::int64_t stamp_ns = 0;
  Eigen::Matrix3d R_world_imu = Eigen::Matrix3d::Identity();
  bool tilt = true;       // roll and pitch measured
  bool heading = true;    // yaw measured
  double sigma_tilt_rad = 0.01;
  double sigma_heading_rad = 0.02;
};

enum class FixVerdict : std::uint8_t { kAccepted, kResynced, kGlitch };

struct FusionCounts {
  std::size_t fixes = 0;
  std::size_t fixes_accepted = 0;
  std::size_t fixes_rejected = 0;  // glitches, non-finite, not newer, too far ahead
  std::size_t resyncs = 0;
  std::size_t attitudes = 0;
  std::size_t solves = 0;
};

class PoseFusion {
 public:
  // `T_imu_lidar`: the rig's. The odometry's frame is the world's at the first sweep (it starts
  // at the anchor); `heading_known`: the anchor had a heading (else the fixes give it, once they
  // spread over 10 m).
  // `anchor_sigma_m`: how well the first pose's position is known.
  PoseFusion(const FusionConfig& config, const Eigen::Isometry3d& T_imu_lidar, bool heading_known,
             double anchor_sigma_m = 2.0);

  // Each sweep's odometry pose (in the odometry's own frame) in time order; `weak_direction`
  // (odometry frame, unit) when the sweep was degenerate along it.
  void add_sweep(std::int64_t stamp_ns, const Eigen::Isometry3d& T_odom_lidar,
                 const std::optional<Eigen::Vector3d>& weak_direction);
  // Measurements, each source's in time order; those after the last sweep wait for the odometry
  // to reach them (up to max_ahead_s after it: later ones are refused).
  void add_fix(const GnssFix& fix);
  void add_attitude(const AttitudeMeasurement& a);

  // The fused pose of the last sweep, and its horizontal σ.
  Eigen::Isometry3d pose() const;
  double horizontal_sigma_m() const { return sigma_h_; }
  const FusionCounts& counts() const { return counts_; }

 private:
  struct Sweep {
    std::int64_t stamp_ns;
    Eigen::Isometry3d T_odom;
    std::optional<Eigen::Vector3d> weak;
  };
  struct Node {
    std::int64_t stamp_ns;
    Eigen::Isometry3d T_odom;   // the odometry's pose of the node's sweep
    Eigen::Isometry3d T_world;  // the estimate
    double weak_sigma_sq = 0.0;  // extra variance along `weak` of the edge into this node
    Eigen::Vector3d weak = Eigen::Vector3d::UnitX();
  };
  struct TiedFix {
    GnssFix fix;
    std::size_t node;                // index in nodes_ at the time it was tied (updated on pops)
    Eigen::Isometry3d T_node_lidar;  // the odometry from the node to the fix's time
  };
  struct TiedAttitude {
    AttitudeMeasurement a;
    std::size_t node;
    Eigen::Matrix3d R_node_lidar;
  };

  std::optional<Eigen::Isometry3d> odometry_at(std::int64_t stamp_ns) const;
  void tie_pending();
  bool may_wait(std::int64_t stamp_ns, std::size_t waiting) const;
  FixVerdict judge(const GnssFix& fix, const Eigen::Isometry3d& T_node_lidar, std::size_t node);
  void add_node(const Sweep& s);
  void pop_oldest();
  void solve();
  void align_heading();

  FusionConfig config_;
  Eigen::Isometry3d T_imu_lidar_;
  Eigen::Isometry3d T_lidar_imu_;
  std::deque<Sweep> sweeps_;  // the odometry of the window's sweeps
  std::deque<Node> nodes_;
  std::deque<TiedFix> fixes_;
  std::deque<TiedAttitude> attitudes_;
  std::deque<GnssFix> pending_fixes_;
  std::deque<AttitudeMeasurement> pending_attitudes_;
  Eigen::Isometry3d prior_T_ = Eigen::Isometry3d::Identity();  // the oldest node's prior
  Matrix6d prior_information_ = Matrix6d::Identity();
  std::optional<std::int64_t> last_fix_ns_;
  std::optional<std::int64_t> last_attitude_ns_;
  static constexpr std::size_t kMaxWaiting = 1024;  // measurements waiting for the odometry
  int rejected_in_a_row_ = 0;
  bool heading_known_ = false;
  double anchor_sigma_m_ = 2.0;
  bool node_added_ = false;  // since the last solve
  std::optional<Matrix6d> second_covariance_;  // the second oldest node's marginal, from the last solve
  double sigma_h_ = 0.0;
  FusionCounts counts_;
};

}  // namespace terrascope::odometry
