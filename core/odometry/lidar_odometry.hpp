#pragma once
// LiDAR odometry (docs/odometry.md): each sweep deskewed by the constant-velocity motion
// estimate across it, downsampled, and registered by point-to-point ICP against a local voxel
// map of the sweeps before it — KISS-ICP's recipe (Vizzo et al., RA-L 2023): the
// correspondence threshold adapts to how far the motion model has been wrong, and a
// Geman–McClure kernel keeps moving objects and outliers from pulling the fit. Each sweep's
// pose comes with a quality figure and a degeneracy check: ICP cannot see motion along a
// direction no surface faces (a tunnel's axis, an open field's plane), so the surface normals
// the sweep met are tallied and a weakly constrained direction is flagged and, alone, held to
// the motion model.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "core/odometry/local_map.hpp"
#include "core/odometry/se3.hpp"
#include "core/sensors/sensor_batch.hpp"

namespace terrascope::odometry {

struct OdometryConfig {
  double min_range_m = 3.0;    // nearer returns are the robot itself
  double max_range_m = 100.0;  // farther ones are dropped; also the local map's radius
  double voxel_size_m = 1.0;   // of the local map
  int max_points_per_voxel = 20;
  // A sweep is downsampled to map_voxel_factor × voxel for the map and to
  // registration_voxel_factor × voxel for ICP (KISS-ICP's α = 0.5 and β = 1.5).
  double map_voxel_factor = 0.5;
  double registration_voxel_factor = 1.5;
  // The adaptive threshold: 3σ of the motion model's error, σ starting here, learnt from the
  // sweeps that moved at least min_motion_m.
  double initial_threshold_m = 2.0;
  double min_motion_m = 0.1;
  double min_threshold_m = 0.1;  // σ never below this: a still robot learns no threshold of 0
  int max_iterations = 500;
  // Point-to-plane where the map's voxel is this thin (point_icp.hpp) and not a line (below).
  // Point-to-point everywhere (KISS-ICP's) measured 59 % on the simulator's default drive: the
  // simulated rings, exact and on open ground, move with the sensor and hold it back.
  double plane_min_thinness = 0.7;
  // A thin voxel less planar than this is one ring's arc (a line): no correspondence. The
  // simulator's default 60 s drive without navigation: 0.050 % and 0.056°/100 m this way, 2.4 %
  // and 1.7°/100 m with a 29 m climb when arcs count as planes — a ring that crosses a wall or
  // the ground moves with the sensor (nearer the wall, lower on it), and matching it to the map's
  // older arc pulls the sensor up or back.
  double line_max_planarity = 0.05;
  double convergence = 1e-4;  // |Δξ| that ends the iterations
  bool deskew = true;
  // Fewer points than this after downsampling: the sweep is not registered.
  std::size_t min_points = 50;
  // Fewer correspondences than this fraction of the points used: registration failed.
  double min_inlier_fraction = 0.2;
  // Degeneracy: the normals of the planes the sweep's points met, Σ n nᵀ / N. A direction whose
  // share is below this is weakly constrained (a share of 1/3 each is a perfect box).
  double degenerate_below = 0.02;
  std::size_t max_planes_sampled = 1500;  // correspondences tallied for the check
};

enum class SweepStatus : std::uint8_t {
  kFirst,              // the first sweep: it starts the map, its pose is the initial one
  kRegistered,         // registered against the local map
  kDegenerate,         // registered, with a weakly constrained direction held to the motion model
  kTooFewPoints,       // not registered: its pose is the motion model's prediction
  kFailed,             // ICP found too few correspondences: the prediction, not added to the map
  kTimeNotIncreasing,  // not after the previous sweep: ignored, the state is unchanged
};

std::string_view to_string(SweepStatus s);
inline bool is_registered(SweepStatus s) { return s == SweepStatus::kRegistered || s == SweepStatus::kDegenerate; }

struct SweepQuality {
  std::size_t points_in = 0;       // finite points within range
  std::size_t points_used = 0;     // after downsampling for registration
  std::size_t correspondences = 0;  // at the last iteration
  int iterations = 0;
  double rms_residual_m = 0.0;     // of the correspondences at the last iteration
  double threshold_m = 0.0;        // the correspondence threshold used
  // The weakest direction's share of the sweep's surface normals (see degenerate_below), and
  // that direction in the map frame.
  double constraint = 0.0;
  Eigen::Vector3d weakest_direction = Eigen::Vector3d::UnitX();
  // How far the result is from the motion model's prediction (translation + rotation × range).
  double model_error_m = 0.0;
};

struct SweepEstimate {
  SweepStatus status = SweepStatus::kFirst;
  std::int64_t stamp_ns = 0;  // the sweep's reference time (SweepInput::stamp_ns): the pose is at it
  Eigen::Isometry3d T_map_lidar = Eigen::Isometry3d::Identity();
  // The motion across the sweep: T(t) = T_map_lidar · exp(velocity · (t − stamp)), t in s.
  Vector6d velocity = Vector6d::Zero();
  SweepQuality quality;
};

// A sweep as the odometry takes it: points in the LiDAR frame with their firing times.
struct SweepInput {
  std::int64_t stamp_ns = 0;  // the reference time
  std::span<const LidarPoint> points;
  std::span<const FiringSpan> firings;  // empty: every point at stamp_ns
};

class LidarOdometry {
 public:
  explicit LidarOdometry(const OdometryConfig& config = {},
                         const Eigen::Isometry3d& initial = Eigen::Isometry3d::Identity());

  SweepEstimate process(const SweepInput& sweep);

  // The last sweep's pose at its middle firing (the initial pose before any sweep).
  const Eigen::Isometry3d& pose() const { return pose_; }
  const LocalMap& map() const { return map_; }
  std::size_t sweeps() const { return sweeps_; }
  const OdometryConfig& config() const { return config_; }

 private:
  struct Prepared {
    std::vector<Eigen::Vector3d> map_points;       // deskewed, in the LiDAR frame at the reference time
    std::vector<Eigen::Vector3d> source_points;    // the registration's subset
    std::size_t points_in = 0;
  };
  // The sweep deskewed to `to_ns` by `velocity`, cut to range and downsampled.
  Prepared prepare(const SweepInput& sweep, const Vector6d& velocity, std::int64_t to_ns) const;
  double threshold() const;
  void learn_model_error(double model_error_m, double motion_m);
  void check_degeneracy(const std::vector<Eigen::Vector3d>& source, const Eigen::Isometry3d& T,
                        double max_distance, SweepQuality& quality) const;

  OdometryConfig config_;
  LocalMap map_;
  Eigen::Isometry3d pose_;
  Vector6d velocity_ = Vector6d::Zero();  // body frame, per second
  std::optional<std::int64_t> last_stamp_ns_;  // the last sweep's reference time
  std::optional<std::int64_t> last_mid_ns_;    // and its middle firing's, where pose_ is
  std::size_t sweeps_ = 0;
  double model_error_sse_ = 0.0;
  std::size_t model_error_samples_ = 0;
};

// Keeps the first point in each voxel of size `voxel_m` (in input order); non-finite points
// are dropped.
std::vector<Eigen::Vector3d> voxel_downsample(std::span<const Eigen::Vector3d> points, double voxel_m);

}  // namespace terrascope::odometry
