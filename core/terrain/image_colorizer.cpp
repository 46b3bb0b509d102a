#include "core/terrain/image_colorizer.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace terrascope {

std::uint8_t view_quality(double distance_m, double radius_fraction) {
  const double proximity = 1.0 / (1.0 + std::max(0.0, distance_m) / 10.0);
  const double r = std::clamp(radius_fraction, 0.0, 1.0);
  const double centrality = 1.0 - 0.5 * r * r;
  return static_cast<std::uint8_t>(std::clamp(std::lround(255.0 * proximity * centrality), 1L, 255L));
}

std::array<std::uint8_t, 3> sample_bilinear_rgb(const cv::Mat& bgr, float u, float v) {
  const int x0 = std::min(static_cast<int>(u), bgr.cols - 2 < 0 ? 0 : bgr.cols - 2);
  const int y0 = std::min(static_cast<int>(v), bgr.rows - 2 < 0 ? 0 : bgr.rows - 2);
  const int x1 = std::min(x0 + 1, bgr.cols - 1);
  const int y1 = std::min(y0 + 1, bgr.rows - 1);
  const float fx = std::clamp(u - static_cast<float>(x0), 0.0F, 1.0F);
  const float fy = std::clamp(v - static_cast<float>(y0), 0.0F, 1.0F);
  const auto* r0 = bgr.ptr<std::uint8_t>(y0);
  const auto* r1 = bgr.ptr<std::uint8_t>(y1);
  std::array<std::uint8_t, 3> rgb{};
  for (int c = 0; c < 3; ++c) {
    const float top = r0[x0 * 3 + c] * (1.0F - fx) + r0[x1 * 3 + c] * fx;
    const float bottom = r1[x0 * 3 + c] * (1.0F - fx) + r1[x1 * 3 + c] * fx;
    const float value = top * (1.0F - fy) + bottom * fy;
    rgb[static_cast<std::size_t>(2 - c)] = static_cast<std::uint8_t>(std::lround(std::clamp(value, 0.0F, 255.0F)));
  }
  return rgb;
}

BatchViews::BatchViews(const SensorBatch& batch, const Trajectory& trajectory, Diagnostics* diagnostics) {
  auto skip = [&](const CameraImage& img, const std::string& why) {
    ++skipped_;
    if (diagnostics != nullptr) {
      diagnostics->warn(WarningKind::kUnusableImage, "batch " + std::to_string(batch.index) + ", camera " +
                                                         std::to_string(img.camera_index) + ": " + why);
    }
  };
  for (const CameraImage& img : batch.images) {
    if (!batch.rig || img.camera_index < 0 || static_cast<std::size_t>(img.camera_index) >= batch.rig->cameras.size()) {
      skip(img, "no calibration for this camera");
      continue;
    }
    const CameraCalibration& cam = batch.rig->cameras[static_cast<std::size_t>(img.camera_index)];
    if (img.bgr.empty() || img.bgr.type() != CV_8UC3 || img.bgr.cols != cam.width_px || img.bgr.rows != cam.height_px) {
      skip(img, "image is empty or not " + std::to_string(cam.width_px) + "x" + std::to_string(cam.height_px) + " BGR");
      continue;
    }
    const auto T_world_imu = trajectory.pose_at(img.stamp_ns);
    if (!T_world_imu) {
      skip(img, "no pose at the image time");
      continue;
    }
    const Eigen::Isometry3d T_cam_world = cam.T_cam_lidar * (*T_world_imu * batch.rig->T_imu_lidar).inverse();
    CameraView view;
    view.P_d = cam.K * T_cam_world.matrix().topRows<3>();
    view.P = view.P_d.cast<float>();
    view.center_world_m = T_cam_world.inverse().translation().cast<float>();
    view.forward_world = T_cam_world.linear().row(2).transpose().cast<float>();
    view.principal_px = Eigen::Vector2f(static_cast<float>(cam.K(0, 2)), static_cast<float>(cam.K(1, 2)));
    const float half_w = std::max(view.principal_px.x(), static_cast<float>(cam.width_px - 1) - view.principal_px.x());
    const float half_h = std::max(view.principal_px.y(), static_cast<float>(cam.height_px - 1) - view.principal_px.y());
    view.corner_radius_px = std::max(1.0F, std::hypot(half_w, half_h));
    view.bgr = img.bgr;
    stamp_ns_ = std::max(stamp_ns_, img.stamp_ns);
    view.camera_index = img.camera_index;
    views_.push_back(view);
  }
}

std::optional<ViewColor> BatchViews::best_view(const Eigen::Vector3f& p, std::uint32_t mask) const {
  std::optional<ViewColor> best;
  for (std::size_t i = 0; i < views_.size(); ++i) {
    if (i < 32 && ((mask >> i) & 1U) == 0U) continue;
    const CameraView& view = views_[i];
    const Eigen::Vector3f q = view.P.leftCols<3>() * p + view.P.col(3);
    if (!(q.z() > 1e-3F)) continue;  // behind the camera (or NaN)
    const float u = q.x() / q.z();
    const float v = q.y() / q.z();
    const cv::Mat& img = view.bgr;
    if (!(u >= 0.0F && v >= 0.0F && u <= static_cast<float>(img.cols - 1) && v <= static_cast<float>(img.rows - 1)))
      continue;
    const double radius = (Eigen::Vector2f(u, v) - view.principal_px).norm() / view.corner_radius_px;
    const std::uint8_t quality = view_quality((p - view.center_world_m).norm(), radius);
    if (best && quality <= best->quality) continue;
    best = ViewColor{sample_bilinear_rgb(img, u, v), quality, view.camera_index, static_cast<int>(i)};
  }
  return best;
}

std::vector<Eigen::Vector3f> BatchViews::centers_m() const {
  std::vector<Eigen::Vector3f> out;
  out.reserve(views_.size());
  for (const CameraView& v : views_) out.push_back(v.center_world_m);
  return out;
}

std::vector<Eigen::Vector3f> BatchViews::forwards() const {
  std::vector<Eigen::Vector3f> out;
  out.reserve(views_.size());
  for (const CameraView& v : views_) out.push_back(v.forward_world);
  return out;
}

}  // namespace terrascope
