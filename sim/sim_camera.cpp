#include "sim/sim_camera.hpp"

#include <algorithm>
#include <cmath>
#include <thread>
#include <vector>

namespace terrascope::sim {
namespace {

Eigen::Vector3f sky(const Eigen::Vector3d& dir_world) {
  const float t = static_cast<float>(std::clamp(dir_world.normalized().z(), 0.0, 1.0));
  return Eigen::Vector3f(0.75F, 0.82F, 0.92F) * (1.0F - t) + Eigen::Vector3f(0.32F, 0.5F, 0.85F) * t;
}

std::uint8_t to_byte(float linear) {
  const float v = std::pow(std::clamp(linear, 0.0F, 1.0F), 1.0F / 2.2F);
  return static_cast<std::uint8_t>(std::lround(v * 255.0F));
}

}  // namespace

cv::Vec3b encode_pixel(const Eigen::Vector3f& c) { return {to_byte(c.z()), to_byte(c.y()), to_byte(c.x())}; }

cv::Mat render_camera(const World& world, const CameraCalibration& cam, const Eigen::Isometry3d& T_world_lidar,
                      int threads) {
  cv::Mat image(cam.height_px, cam.width_px, CV_8UC3);
  const Eigen::Isometry3d T_world_cam = T_world_lidar * cam.T_cam_lidar.inverse();
  const Eigen::Matrix3d K_inv = cam.K.inverse();
  const Eigen::Vector3d origin = T_world_cam.translation();
  auto render_rows = [&](int row_begin, int row_step) {
    for (int v = row_begin; v < cam.height_px; v += row_step) {
      auto* row = image.ptr<cv::Vec3b>(v);
      for (int u = 0; u < cam.width_px; ++u) {
        const Eigen::Vector3d dir = T_world_cam.linear() * (K_inv * Eigen::Vector3d(u, v, 1.0));
        const auto hit = world.cast(origin, dir, 0.05, 500.0);
        row[u] = encode_pixel(hit ? world.shaded_color(*hit) : sky(dir));
      }
    }
  };
  threads = std::max(1, threads);
  std::vector<std::jthread> workers;
  for (int t = 1; t < threads; ++t) workers.emplace_back(render_rows, t, threads);
  render_rows(0, threads);
  return image;
}

}  // namespace terrascope::sim
