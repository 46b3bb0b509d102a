#pragma once
// Synthetic inputs for the texture painters' tests and benchmarks: pinhole views placed by
// hand in node-local metres, camera images with fine texture, and empty jobs to fill.

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "core/terrain/texture_job.hpp"

namespace terrascope {

// The rig's cameras are about this: 659 × 493 with a ~79° horizontal field of view.
struct PinholeIntrinsics {
  double fx = 400.0;
  double fy = 400.0;
  double cx = 329.0;
  double cy = 246.0;
  int width = 659;
  int height = 493;
};

// A view from P = K·[R | −R·C] (camera x right, y down, z forward), in node-local metres.
TextureView pinhole_view(int image, const PinholeIntrinsics& k, const Eigen::Matrix3d& R_camera_node,
                         const Eigen::Vector3d& center_m);
// A level camera turned by yaw (from +x towards +y) and tilted down by pitch_down.
TextureView looking_view(int image, const PinholeIntrinsics& k, const Eigen::Vector3d& center_m, double yaw_rad,
                         double pitch_down_rad);

// 8-bit BGR with detail at every scale: a 6-pixel checkerboard, a gradient across the image
// and per-pixel noise, different for every seed.
cv::Mat textured_image(int width, int height, std::uint32_t seed);

// A job with all heights 0, all vertices seen by no view, and no views; images attached.
TextureJob flat_job(std::shared_ptr<const TextureImages> images);
int job_vertex(int ix, int iy);  // index into TextureJob::heights of vertex (ix, iy), ix ∈ [−1, 128]

}  // namespace terrascope
