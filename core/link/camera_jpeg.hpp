#pragma once
// A camera frame's JPEG, checked before it is decoded: the frame header (SOFn) is read from the
// bytes by hand, and OpenCV decodes only an image of the size the robot's profile gives that
// camera. A frame from the link claiming 65535 × 65535 pixels therefore costs nothing (OpenCV
// alone would allocate up to 2^30 pixels for it), and an image of the wrong size — which the
// camera's intrinsics would paint in the wrong place — is refused by name.

#include <cstddef>
#include <optional>
#include <span>
#include <string>

#include <opencv2/core/mat.hpp>

#include "core/base/error.hpp"
#include "core/geometry/calibration.hpp"

namespace terrascope {

struct JpegHeader {
  int width_px = 0, height_px = 0;
  int components = 0;  // 1 grey, 3 colour, 4 CMYK
  int precision_bits = 0;
};

// The JPEG's frame header, or nothing with the reason in `why`: not a JPEG (no start-of-image
// marker), a marker segment running past the end, a scan or the end of the image before any
// frame header, two frame headers, a height of 0 (defined later by a DNL marker, which no
// decoder here supports), or a frame header that is too short.
std::optional<JpegHeader> read_jpeg_header(std::span<const std::byte> jpeg, std::string& why);

// The frame's image decoded to BGR when its header says a JPEG of `camera`'s size; otherwise an
// empty image and one kBadRecord warning naming `where`, the sizes and the reason.
cv::Mat decode_camera_jpeg(std::span<const std::byte> jpeg, const CameraCalibration& camera, Diagnostics& diagnostics,
                           const std::string& where);

}  // namespace terrascope
