#pragma once
// Colors for world points from the camera images of one batch (PDB voxels, color-mesh
// vertices): every image whose camera sees the point is a candidate view, and the best view
// wins — the closest and most central (docs/architecture.md §4). Occlusion is the caller's: it
// passes the views that see the point as a mask (core/terrain/occlusion_scene).

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "core/base/error.hpp"
#include "core/geometry/pose.hpp"
#include "core/sensors/sensor_batch.hpp"

namespace terrascope {

struct ViewColor {
  std::array<std::uint8_t, 3> rgb{};
  std::uint8_t quality = 0;  // 1–255, higher is better
  int camera_index = -1;
  int view_index = -1;  // into BatchViews::all()
};

// The quality of a view of a point `distance_m` from the camera whose pixel lies at
// `radius_fraction` of the way from the principal point to the image corner (0 centre, 1
// corner): 255 up close in the centre, falling with distance and towards the edges; ≥ 1.
std::uint8_t view_quality(double distance_m, double radius_fraction);

// One usable image of a batch with the camera's geometry at the image's time.
struct CameraView {
  Eigen::Matrix<float, 3, 4> P;    // K · T_cam_world
  Eigen::Matrix<double, 3, 4> P_d;  // the same in double (re-anchored per texture node)
  Eigen::Vector3f center_world_m;
  Eigen::Vector3f forward_world;  // the optical axis
  Eigen::Vector2f principal_px;
  float corner_radius_px = 1.0F;
  cv::Mat bgr;  // shares the batch's pixels
  int camera_index = 0;
};

class BatchViews {
 public:
  // The batch's images, each with the camera pose at the image's own time. Images that are
  // empty, not 8-bit BGR of the calibrated size, from an unknown camera or at a time the
  // trajectory cannot place are left out and reported to `diagnostics` (when given).
  BatchViews(const SensorBatch& batch, const Trajectory& trajectory, Diagnostics* diagnostics = nullptr);

  // The best view of a point among the views whose bit is set in `mask` (bit i: view i).
  std::optional<ViewColor> best_view(const Eigen::Vector3f& p_world_m, std::uint32_t mask = ~0U) const;
  const std::vector<CameraView>& all() const { return views_; }
  std::size_t views() const { return views_.size(); }
  bool empty() const { return views_.empty(); }
  std::int64_t stamp_ns() const { return stamp_ns_; }  // the newest image's time
  // The camera centres and viewing directions (world), for range and frustum culling.
  std::vector<Eigen::Vector3f> centers_m() const;
  std::vector<Eigen::Vector3f> forwards() const;
  std::size_t images_skipped() const { return skipped_; }

 private:
  std::vector<CameraView> views_;
  std::size_t skipped_ = 0;
  std::int64_t stamp_ns_ = 0;
};

// Bilinear sample of an 8-bit BGR image at (u, v), pixel centres at integer coordinates;
// returns RGB. (u, v) must lie within [0, cols − 1] × [0, rows − 1].
std::array<std::uint8_t, 3> sample_bilinear_rgb(const cv::Mat& bgr, float u, float v);

}  // namespace terrascope
