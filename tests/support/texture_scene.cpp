#include "tests/support/texture_scene.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Geometry>

namespace terrascope {

TextureView pinhole_view(int image, const PinholeIntrinsics& k, const Eigen::Matrix3d& R_camera_node,
                         const Eigen::Vector3d& center_m) {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();
  K(0, 0) = k.fx, K(1, 1) = k.fy, K(0, 2) = k.cx, K(1, 2) = k.cy;
  Eigen::Matrix<double, 3, 4> Rt;
  Rt.leftCols<3>() = R_camera_node;
  Rt.col(3) = -R_camera_node * center_m;
  const Eigen::Matrix<double, 3, 4> P = K * Rt;
  TextureView v;
  v.image = image;
  for (Eigen::Index r = 0; r < 3; ++r) {
    for (Eigen::Index c = 0; c < 4; ++c) v.P[static_cast<std::size_t>(r * 4 + c)] = static_cast<float>(P(r, c));
  }
  v.center_m = {static_cast<float>(center_m.x()), static_cast<float>(center_m.y()), static_cast<float>(center_m.z())};
  v.principal_px = {static_cast<float>(k.cx), static_cast<float>(k.cy)};
  const double w = k.width - 1, h = k.height - 1;
  const double radius = std::max(
      {std::hypot(k.cx, k.cy), std::hypot(w - k.cx, k.cy), std::hypot(k.cx, h - k.cy), std::hypot(w - k.cx, h - k.cy)});
  v.corner_radius_px = static_cast<float>(radius);
  return v;
}

TextureView looking_view(int image, const PinholeIntrinsics& k, const Eigen::Vector3d& center_m, double yaw_rad,
                         double pitch_down_rad) {
  const Eigen::Vector3d forward(std::cos(yaw_rad) * std::cos(pitch_down_rad),
                                std::sin(yaw_rad) * std::cos(pitch_down_rad), -std::sin(pitch_down_rad));
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d down = forward.cross(right);
  Eigen::Matrix3d R;
  R.row(0) = right.transpose();
  R.row(1) = down.transpose();
  R.row(2) = forward.transpose();
  return pinhole_view(image, k, R, center_m);
}

cv::Mat textured_image(int width, int height, std::uint32_t seed) {
  cv::Mat img(height, width, CV_8UC3);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> noise(-40, 40);
  const int phase = static_cast<int>(seed % 6U);
  for (int y = 0; y < height; ++y) {
    auto* row = img.ptr<std::uint8_t>(y);
    for (int x = 0; x < width; ++x) {
      const bool dark = (((x + phase) / 6) + (y / 6)) % 2 == 0;
      const int base = dark ? 50 : 170;
      const int gx = 60 * x / width, gy = 60 * y / height;
      row[3 * x + 0] = static_cast<std::uint8_t>(std::clamp(base + gx + noise(rng), 0, 255));
      row[3 * x + 1] = static_cast<std::uint8_t>(std::clamp(base + gy + noise(rng), 0, 255));
      row[3 * x + 2] = static_cast<std::uint8_t>(std::clamp(255 - base - gx + noise(rng), 0, 255));
    }
  }
  return img;
}

TextureJob flat_job(std::shared_ptr<const TextureImages> images) {
  TextureJob job;
  job.heights.assign(kJobGridVertices, 0.0F);
  job.visibility.assign(kJobGridVertices, 0U);
  job.images = std::move(images);
  return job;
}

int job_vertex(int ix, int iy) { return (iy + 1) * kJobGridSide + ix + 1; }

}  // namespace terrascope
