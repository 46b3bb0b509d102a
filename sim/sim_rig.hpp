#pragma once
// The simulated robot's sensors: an HDL-32E on the roof and three 659 × 493 cameras facing
// front, front-left and front-right (the paper's rig), in the same calibration types the
// KITTI reader fills.

#include "core/geometry/calibration.hpp"

namespace terrascope::sim {

struct SimRigConfig {
  int image_width_px = 659;
  int image_height_px = 493;
  double focal_px = 400.0;         // 79° horizontal field of view
  double side_camera_yaw_deg = 50.0;
  double camera_pitch_down_deg = 8.0;
};

RigCalibration make_sim_rig(const SimRigConfig& config = {});

// Camera frame convention (OpenCV): x right, y down, z forward.
Eigen::Isometry3d T_lidar_camera(double yaw_deg, double pitch_down_deg, const Eigen::Vector3d& t_lidar_m);

}  // namespace terrascope::sim
