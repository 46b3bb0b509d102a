#pragma once
// Camera images of the simulated world, rendered by casting one ray per pixel.

#include <opencv2/core/mat.hpp>

#include "core/geometry/calibration.hpp"
#include "sim/world.hpp"

namespace terrascope::sim {

// 8-bit sRGB-style encoding of a linear colour, as the cameras store it (B, G, R order).
cv::Vec3b encode_pixel(const Eigen::Vector3f& linear_rgb);

// Renders camera `cam` of a LiDAR at T_world_lidar, on `threads` threads.
cv::Mat render_camera(const World& world, const CameraCalibration& cam, const Eigen::Isometry3d& T_world_lidar,
                      int threads = 2);

}  // namespace terrascope::sim
