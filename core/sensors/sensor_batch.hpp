#pragma once
// What every source (KITTI log, Velodyne capture, simulator, live link) hands to the
// pipeline: 0.1 s of LiDAR points, the camera images of that window and the navigation
// samples that cover it (docs/architecture.md §1).

#include <cstdint>
#include <memory>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/geometry/calibration.hpp"
#include "core/geometry/nav_sample.hpp"

namespace terrascope {

// A LiDAR return in the sensor frame (x forward, y left, z up for Velodyne and KITTI).
struct LidarPoint {
  float x_m = 0.0F;
  float y_m = 0.0F;
  float z_m = 0.0F;
  float intensity = 0.0F;  // reflectance in [0, 1]
};

// A run of consecutive points measured at one instant (one Velodyne firing, or a whole
// motion-compensated KITTI sweep). Registration uses one pose per span.
struct FiringSpan {
  std::int64_t stamp_ns = 0;
  std::uint32_t begin = 0;  // index of the first point
  std::uint32_t end = 0;    // one past the last point
};

struct LidarSweep {
  std::int64_t stamp_ns = 0;
  std::vector<LidarPoint> points;
  std::vector<FiringSpan> firings;  // covers `points` in order, non-overlapping
};

struct CameraImage {
  int camera_index = 0;  // index into RigCalibration::cameras
  std::int64_t stamp_ns = 0;
  cv::Mat bgr;  // 8-bit, 3 channels; empty when images were not loaded
};

// What placed a batch's sweep: the source's own navigation as it came, or LiDAR odometry
// (alone, or fused with the source's GNSS/IMU) whose poses replaced it (docs/odometry.md).
enum class PlacedBy : std::uint8_t { kSourceNavigation, kLidarOdometry, kFused };

// "ins", "lidar", "fused": the `--navigation` names.
inline const char* to_string(PlacedBy by) {
  switch (by) {
    case PlacedBy::kSourceNavigation: return "ins";
    case PlacedBy::kLidarOdometry: return "lidar";
    case PlacedBy::kFused: return "fused";
  }
  return "?";
}

struct SweepPlacement {
  PlacedBy by = PlacedBy::kSourceNavigation;
  bool registered = false;      // odometry: the sweep was registered (else its pose is predicted)
  bool degenerate = false;      // odometry: a direction the sweep's surfaces barely constrain
  std::uint8_t status = 0;      // odometry: its SweepStatus
  double constraint = 0.0;      // odometry: the weakest direction's share of the surface normals
  double rms_residual_m = 0.0;  // odometry: of ICP's correspondences
  double position_sigma_m = 0.0;  // fused: the estimate's horizontal standard deviation (0: none)
};

struct SensorBatch {
  std::size_t index = 0;      // position in the source, 0-based
  std::int64_t stamp_ns = 0;  // the batch's reference time (the sweep's time)
  LidarSweep lidar;
  std::vector<CameraImage> images;
  std::vector<NavSample> nav;  // samples covering the batch, in time order
  // Samples after `nav` that a log already holds (the next batches'), for the trajectory's
  // smoothing only (TrajectoryConfig): with them a batch's last firings and images take poses
  // smoothed on both sides. Empty where the future is unknown (live).
  std::vector<NavSample> nav_ahead;
  std::shared_ptr<const RigCalibration> rig;
  std::size_t packets = 0;  // sensor data packets the sweep was decoded from (0: not from packets)
  SweepPlacement placement;
};

}  // namespace terrascope
