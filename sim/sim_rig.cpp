#include "sim/sim_rig.hpp"

#include <numbers>

#include "core/geometry/pose.hpp"

namespace terrascope::sim {

Eigen::Isometry3d T_lidar_camera(double yaw_deg, double pitch_down_deg, const Eigen::Vector3d& t_lidar_m) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  // Camera axes in LiDAR axes: z (forward) → x, x (right) → −y, y (down) → −z.
  Eigen::Matrix3d base;
  base << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = attitude_from_oxts(0.0, pitch_down_deg * kDeg, yaw_deg * kDeg) * base;
  T.translation() = t_lidar_m;
  return T;
}

RigCalibration make_sim_rig(const SimRigConfig& c) {
  constexpr double kDeg = std::numbers::pi / 180.0;
  RigCalibration rig;
  // The LiDAR sits 1.3 m above and 0.2 m ahead of the IMU, mounted a little askew.
  rig.T_imu_lidar.linear() = attitude_from_oxts(0.5 * kDeg, -0.8 * kDeg, 1.2 * kDeg);
  rig.T_imu_lidar.translation() = Eigen::Vector3d(0.2, 0.0, 1.3);
  const struct {
    const char* name;
    double yaw_deg;
    double y_m;
  } cams[] = {{"image_00", 0.0, 0.0}, {"image_01", c.side_camera_yaw_deg, 0.12}, {"image_02", -c.side_camera_yaw_deg, -0.12}};
  for (const auto& cam : cams) {
    CameraCalibration cal;
    cal.name = cam.name;
    cal.width_px = c.image_width_px;
    cal.height_px = c.image_height_px;
    cal.K << c.focal_px, 0, (c.image_width_px - 1) / 2.0, 0, c.focal_px, (c.image_height_px - 1) / 2.0, 0, 0, 1;
    cal.T_cam_lidar = T_lidar_camera(cam.yaw_deg, c.camera_pitch_down_deg, {0.15, cam.y_m, -0.25}).inverse();
    rig.cameras.push_back(cal);
  }
  return rig;
}

}  // namespace terrascope::sim
