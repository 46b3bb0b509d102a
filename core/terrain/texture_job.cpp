#include "core/terrain/texture_job.hpp"

namespace terrascope {

bool paintable_image(const cv::Mat& bgr) { return bgr.type() == CV_8UC3 && bgr.cols >= 2 && bgr.rows >= 2; }

bool valid_texture_job(const TextureJob& job, std::span<const std::uint32_t> texels) {
  if (texels.size() != static_cast<std::size_t>(kTextureTexels) || job.heights.size() != kJobGridVertices ||
      job.visibility.size() != kJobGridVertices || !job.images || job.views.size() > kMaxJobViews) {
    return false;
  }
  const std::vector<cv::Mat>& images = job.images->bgr;
  return std::all_of(job.views.begin(), job.views.end(), [&](const TextureView& v) {
    return v.image >= 0 && static_cast<std::size_t>(v.image) < images.size() &&
           paintable_image(images[static_cast<std::size_t>(v.image)]) && std::isfinite(v.corner_radius_px) &&
           v.corner_radius_px > 0.0F;
  });
}

}  // namespace terrascope
