#include "core/link/camera_jpeg.hpp"

#include "core/sensors/camera_image_decode.hpp"

namespace terrascope {

cv::Mat decode_camera_jpeg(std::span<const std::byte> jpeg, const CameraCalibration& camera, Diagnostics& diagnostics,
                           const std::string& where) {
  std::string why;
  cv::Mat bgr = decode_camera_image(jpeg, camera, ImageFormats::kJpeg, why);
  if (bgr.empty()) {
    diagnostics.warn(WarningKind::kUnusableImage, where + ": a frame of camera " + camera.name + " (" +
                                                  std::to_string(camera.width_px) + " × " +
                                                  std::to_string(camera.height_px) + " px) not decoded: " + why);
  }
  return bgr;
}

}  // namespace terrascope
