#pragma once
// The odometry as the pipeline's navigation (docs/odometry.md): each batch's sweep goes through
// the LiDAR odometry, and the batch's navigation samples are replaced by the poses it found —
// at the sweep's first, middle and last firing, so that registration places each firing on the
// same constant-velocity motion the sweep was deskewed by. Registration, texturing and the
// store then take them as they take an INS's: nothing after this stage knows the difference
// but the batch's placement record.
//
// The map's anchor is the source's navigation at the first sweep: the pose interpolated there
// from the first batch's full-pose samples, else its latest fix at or before the sweep (its
// course as the heading), else the origin of the Earth's frame (latitude 0, longitude 0) with
// the sensor level and facing east.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "core/geometry/geodesy.hpp"
#include "core/odometry/gnss_from_ins.hpp"
#include "core/odometry/lidar_odometry.hpp"
#include "core/odometry/navigation_mode.hpp"
#include "core/odometry/pose_fusion.hpp"
#include "core/sensors/sensor_batch.hpp"

namespace terrascope::odometry {

// How fast a robot may go, for how far it can have moved between a fix and the sweep it anchors.
inline constexpr double kMaxRobotSpeedMps = 40.0;

struct NavigatorConfig {
  // kLidar: the odometry alone after the anchor; kFused: with every fix and attitude the source
  // gives (kAuto and kIns are resolved before a navigator is made: see NavigatedSource).
  NavigationMode mode = NavigationMode::kLidar;
  OdometryConfig odometry;
  FusionConfig fusion;
  // The source's INS turned into GNSS fixes before anything uses it (gnss_from_ins.hpp).
  GnssFromIns gnss_from_ins;
  // For a log whose first batch holds no fix: its first fix (NavigatedSource looks ahead).
  std::optional<NavSample> anchor_hint;
  // A fix's σ when its source gives none (a $GPRMC fix has no accuracy field).
  double default_fix_sigma_m = 2.0;
};

// One batch's pose as the odometry placed it.
struct Placement {
  std::int64_t stamp_ns = 0;
  Eigen::Isometry3d T_world_lidar = Eigen::Isometry3d::Identity();
  SweepStatus status = SweepStatus::kFirst;
  SweepQuality quality;
};

struct NavigatorCounts {
  std::size_t sweeps = 0;
  std::size_t registered = 0;
  std::size_t degenerate = 0;
  std::size_t too_few_points = 0;
  std::size_t failed = 0;
  std::size_t time_not_increasing = 0;
};

class OdometryNavigator {
 public:
  explicit OdometryNavigator(const NavigatorConfig& config = {});

  // Runs the sweep through the odometry and replaces batch.nav (and nav_ahead, which no longer
  // applies) with its poses; fills batch.placement. Batches come in time order.
  Placement navigate(SensorBatch& batch);

  // The anchor, once the first batch has set it.
  const std::optional<LocalTangentPlane>& world() const { return world_; }
  const NavigatorCounts& counts() const { return counts_; }
  // The fusion's counts (fixes accepted, rejected as glitches, resyncs); zero in kLidar.
  FusionCounts fusion_counts() const { return fusion_ ? fusion_->counts() : FusionCounts{}; }

 private:
  // The world frame and the first pose: whether it has a heading, and how well its position is
  // known (the origin with no fix at all: unknown).
  struct Anchor {
    bool heading = false;
    double position_sigma_m = 1e4;
  };
  Anchor set_anchor(const SensorBatch& batch);
  void feed_fusion(const SensorBatch& batch);
  std::vector<NavSample> samples_of(const SensorBatch& batch, const SweepEstimate& e) const;

  NavigatorConfig config_;
  std::optional<LidarOdometry> odometry_;
  std::optional<PoseFusion> fusion_;
  std::optional<std::int64_t> last_fed_ns_;  // the newest navigation sample given to the fusion
  std::optional<LocalTangentPlane> world_;
  Eigen::Isometry3d T_imu_lidar_ = Eigen::Isometry3d::Identity();
  std::optional<std::int64_t> last_sample_ns_;
  NavigatorCounts counts_;
};

}  // namespace terrascope::odometry
