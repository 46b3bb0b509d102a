// Fuzz target: arbitrary bytes as a camera frame's JPEG, as the link decodes it for a 32 × 24
// camera: the header reader returns a size or a reason, and the decode gives an image of the
// camera's size or nothing (with one warning) — never an image of another size, never a crash.
#include <cstdlib>
#include <span>
#include <string>

#include "core/link/camera_jpeg.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = std::as_bytes(std::span(data, size));
  std::string why;
  const std::optional<terrascope::ImageHeader> header = terrascope::read_jpeg_header(bytes, why);
  if (!header && why.empty()) std::abort();
  if (header && (header->width_px < 1 || header->height_px < 1 || header->width_px > 65535 || header->height_px > 65535)) {
    std::abort();
  }
  terrascope::CameraCalibration camera;
  camera.name = "fuzz";
  camera.width_px = 32;
  camera.height_px = 24;
  terrascope::Diagnostics diag;
  const cv::Mat bgr = terrascope::decode_camera_jpeg(bytes, camera, diag, "fuzz");
  if (bgr.empty() != (diag.total() == 1)) std::abort();
  if (!bgr.empty() && (bgr.cols != 32 || bgr.rows != 24 || bgr.type() != CV_8UC3)) std::abort();
  if (!bgr.empty() && (!header || header->width_px != 32 || header->height_px != 24)) std::abort();
  return 0;
}
