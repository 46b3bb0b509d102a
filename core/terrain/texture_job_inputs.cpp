#include "core/terrain/texture_job_inputs.hpp"

#include <cmath>

#include <Eigen/Core>

namespace terrascope {

std::shared_ptr<const TextureImages> texture_images(const BatchViews& views, std::uint64_t id) {
  auto images = std::make_shared<TextureImages>();
  images->id = id;
  images->stamp_ns = views.stamp_ns();
  for (const CameraView& v : views.all()) {
    images->bgr.push_back(v.bgr.isContinuous() ? v.bgr : v.bgr.clone());
    images->camera_index.push_back(v.camera_index);
  }
  return images;
}

// A vertex is the top voxel's first point and carries the LiDAR's noise; seen at a grazing
// angle from a camera 1.7 m up, 2 cm of height error moves the texel's projection by ~20 cm at
// 20 m (the road's edge line came out ragged).
void smooth_job_heights(std::vector<float>& h, int radius) {
  const std::vector<float> raw = h;
  for (int gy = 0; gy < kJobGridSide; ++gy) {
    for (int gx = 0; gx < kJobGridSide; ++gx) {
      const auto i = static_cast<std::size_t>(gy * kJobGridSide + gx);
      if (!(raw[i] > kNoHeight)) continue;
      float sum = 0.0F;
      int n = 0;
      for (int dy = -radius; dy <= radius; ++dy) {
        for (int dx = -radius; dx <= radius; ++dx) {
          const int x = gx + dx, y = gy + dy;
          if (x < 0 || y < 0 || x >= kJobGridSide || y >= kJobGridSide) continue;
          const float z = raw[static_cast<std::size_t>(y * kJobGridSide + x)];
          if (!(z > kNoHeight) || std::abs(z - raw[i]) > 0.1F) continue;
          sum += z;
          ++n;
        }
      }
      h[i] = sum / static_cast<float>(n);
    }
  }
}

void set_job_views(TextureJob& job, std::span<const CameraView> cameras, CellKey origin, double cell_size_m) {
  const double cell = cell_size_m;
  const Eigen::Vector3d origin_m(static_cast<double>(origin.x) * cell, static_cast<double>(origin.y) * cell, 0.0);
  job.origin_m = {origin_m.x(), origin_m.y(), origin_m.z()};
  for (std::size_t v = 0; v < cameras.size(); ++v) {
    const CameraView& cam = cameras[v];
    TextureView tv;
    tv.image = static_cast<int>(v);
    const Eigen::Matrix<double, 3, 4>& P = cam.P_d;
    const Eigen::Vector3d t = P.leftCols<3>() * origin_m + P.col(3);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) tv.P[static_cast<std::size_t>(r * 4 + c)] = static_cast<float>(P(r, c));
      tv.P[static_cast<std::size_t>(r * 4 + 3)] = static_cast<float>(t(r));
    }
    const Eigen::Vector3d center = cam.center_world_m.cast<double>() - origin_m;
    tv.center_m = {static_cast<float>(center.x()), static_cast<float>(center.y()), static_cast<float>(center.z())};
    tv.principal_px = {cam.principal_px.x(), cam.principal_px.y()};
    tv.corner_radius_px = cam.corner_radius_px;
    job.views.push_back(tv);
  }
}

}  // namespace terrascope
