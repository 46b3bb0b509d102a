#pragma once
// Sensor calibration of a robot: the LiDAR's pose on the IMU and each camera's pinhole model
// and pose relative to the LiDAR (docs/architecture.md §3).

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

namespace terrascope {

// The largest camera image a calibration may give (8192 × 8192 pixels): images are decoded only
// at their camera's size (core/sensors/camera_image_decode.hpp), so this bounds what one image
// can allocate (192 MiB of BGR).
inline constexpr long kMaxCameraPixels = 8192L * 8192L;

// A rectified pinhole camera: pixel = K · (T_cam_lidar · p_lidar), u = X/Z, v = Y/Z.
struct CameraCalibration {
  std::string name;  // e.g. "image_02"
  int width_px = 0;
  int height_px = 0;
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  Eigen::Isometry3d T_cam_lidar = Eigen::Isometry3d::Identity();

  // The pixel (u right, v down, origin at the top-left pixel's centre) of a LiDAR-frame point,
  // or nothing when it is behind the camera or outside the image.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_lidar_m) const;
  Eigen::Matrix<double, 3, 4> projection_matrix() const;  // K · [R | t] of T_cam_lidar
};

struct RigCalibration {
  Eigen::Isometry3d T_imu_lidar = Eigen::Isometry3d::Identity();
  std::vector<CameraCalibration> cameras;
};

// Projects a 3×3 matrix that is within `tolerance` (Frobenius norm of RᵀR − I) of a rotation
// onto the nearest rotation; throws CalibrationError naming `what` otherwise.
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& m, const std::string& what,
                                 double tolerance = 1e-3);

}  // namespace terrascope
