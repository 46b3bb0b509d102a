#pragma once
// A camera image's bytes decoded only when their header (core/base/image_header.hpp) says the
// size the camera's calibration has: an image of another size would be painted in the wrong
// place by the camera's intrinsics, and a header claiming 65535 × 65535 pixels is refused
// before OpenCV (which would allocate up to 2^30 pixels for it) sees the bytes.

#include <cstddef>
#include <span>
#include <string>

#include <opencv2/core/mat.hpp>

#include "core/geometry/calibration.hpp"

namespace terrascope {

enum class ImageFormats { kJpeg, kJpegOrPng };

// The image as 8-bit BGR, or an empty image with the reason in `why` ("it is 640 × 480 px",
// "not a JPEG (no start-of-image marker)", "its image data did not decode", ...).
cv::Mat decode_camera_image(std::span<const std::byte> bytes, const CameraCalibration& camera, ImageFormats formats,
                            std::string& why);

}  // namespace terrascope
