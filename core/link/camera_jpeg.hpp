#pragma once
// A camera frame's JPEG as the link decodes it: only an image of the size the robot's profile
// gives that camera, its header read first (core/sensors/camera_image_decode.hpp), so a frame
// claiming 65535 × 65535 pixels costs nothing and one of the wrong size is refused by name.

#include <cstddef>
#include <span>
#include <string>

#include <opencv2/core/mat.hpp>

#include "core/base/error.hpp"
#include "core/base/image_header.hpp"
#include "core/geometry/calibration.hpp"

namespace terrascope {

// The frame's image decoded to BGR when its header says a JPEG of `camera`'s size; otherwise an
// empty image and one kUnusableImage warning naming `where`, the camera, its size and the reason.
cv::Mat decode_camera_jpeg(std::span<const std::byte> jpeg, const CameraCalibration& camera, Diagnostics& diagnostics,
                           const std::string& where);

}  // namespace terrascope
