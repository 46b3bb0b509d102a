#include "core/sensors/camera_image_decode.hpp"

#include <optional>

#include <opencv2/imgcodecs.hpp>

#include "core/base/image_header.hpp"

namespace terrascope {

cv::Mat decode_camera_image(std::span<const std::byte> bytes, const CameraCalibration& camera, ImageFormats formats,
                            std::string& why) {
  std::optional<ImageHeader> header;
  const bool png = formats == ImageFormats::kJpegOrPng && bytes.size() >= 1 && bytes[0] == std::byte{0x89};
  header = png ? read_png_header(bytes, why) : read_jpeg_header(bytes, why);
  if (!header) return {};
  if (header->width_px != camera.width_px || header->height_px != camera.height_px) {
    why = "it is " + std::to_string(header->width_px) + " × " + std::to_string(header->height_px) + " px";
    return {};
  }
  if (!png && header->components != 1 && header->components != 3) {
    why = "it has " + std::to_string(header->components) + " colour components";
    return {};
  }
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<std::byte*>(bytes.data()));
  cv::Mat bgr;
  try {
    bgr = cv::imdecode(raw, cv::IMREAD_COLOR);
  } catch (const cv::Exception&) {
    bgr.release();
  }
  if (bgr.cols != camera.width_px || bgr.rows != camera.height_px || bgr.type() != CV_8UC3) {
    why = "its image data did not decode";
    return {};
  }
  return bgr;
}

}  // namespace terrascope
