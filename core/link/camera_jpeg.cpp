#include "core/link/camera_jpeg.hpp"

#include <opencv2/imgcodecs.hpp>

namespace terrascope {
namespace {

int u8(std::span<const std::byte> b, std::size_t at) { return std::to_integer<int>(b[at]); }
int be16(std::span<const std::byte> b, std::size_t at) { return (u8(b, at) << 8) | u8(b, at + 1); }

// Frame headers: SOF0–SOF15 but DHT (C4), JPG (C8) and DAC (CC), which share the range.
bool is_frame_header(int marker) {
  return marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
}

// Markers without a length: TEM, RST0–7, SOI, EOI.
bool stands_alone(int marker) { return marker == 0x01 || (marker >= 0xD0 && marker <= 0xD9); }

}  // namespace

std::optional<JpegHeader> read_jpeg_header(std::span<const std::byte> jpeg, std::string& why) {
  if (jpeg.size() < 2 || u8(jpeg, 0) != 0xFF || u8(jpeg, 1) != 0xD8) {
    why = "not a JPEG (no start-of-image marker)";
    return std::nullopt;
  }
  std::optional<JpegHeader> header;
  std::size_t at = 2;
  for (;;) {
    if (at >= jpeg.size()) {
      why = "it ends before its first scan";
      break;
    }
    if (u8(jpeg, at) != 0xFF) {
      why = "no marker at byte " + std::to_string(at);
      break;
    }
    while (at < jpeg.size() && u8(jpeg, at) == 0xFF) ++at;  // fill bytes
    if (at >= jpeg.size()) {
      why = "it ends in fill bytes";
      break;
    }
    const int marker = u8(jpeg, at++);
    if (marker == 0xD9) {
      why = "the end-of-image marker comes before any scan";
      break;
    }
    if (stands_alone(marker)) continue;
    if (at + 2 > jpeg.size() || be16(jpeg, at) < 2 || at + static_cast<std::size_t>(be16(jpeg, at)) > jpeg.size()) {
      why = "the segment of marker 0xFF" + std::to_string(marker) + " at byte " + std::to_string(at - 2) +
            " runs past the end";
      break;
    }
    const std::size_t length = static_cast<std::size_t>(be16(jpeg, at));
    if (marker == 0xDA) {  // start of scan: the headers are over
      if (!header) why = "a scan comes before the frame header";
      return header;
    }
    if (is_frame_header(marker)) {
      if (header) {
        why = "it has two frame headers";
        break;
      }
      if (length < 8) {
        why = "its frame header is " + std::to_string(length) + " bytes long";
        break;
      }
      header = JpegHeader{.width_px = be16(jpeg, at + 5),
                          .height_px = be16(jpeg, at + 3),
                          .components = u8(jpeg, at + 7),
                          .precision_bits = u8(jpeg, at + 2)};
      if (header->height_px == 0 || header->width_px == 0) {
        why = "its frame header gives a size of 0 pixels";
        break;
      }
    }
    at += length;
  }
  return std::nullopt;
}

cv::Mat decode_camera_jpeg(std::span<const std::byte> jpeg, const CameraCalibration& camera, Diagnostics& diagnostics,
                           const std::string& where) {
  std::string why;
  const std::optional<JpegHeader> header = read_jpeg_header(jpeg, why);
  const std::string camera_size = std::to_string(camera.width_px) + " × " + std::to_string(camera.height_px) + " px";
  if (header && (header->width_px != camera.width_px || header->height_px != camera.height_px)) {
    why = "it is " + std::to_string(header->width_px) + " × " + std::to_string(header->height_px) + " px";
  } else if (header && header->components != 1 && header->components != 3) {
    why = "it has " + std::to_string(header->components) + " colour components";
  } else if (header) {
    const cv::Mat raw(1, static_cast<int>(jpeg.size()), CV_8UC1, const_cast<std::byte*>(jpeg.data()));
    cv::Mat bgr;
    try {
      bgr = cv::imdecode(raw, cv::IMREAD_COLOR);
    } catch (const cv::Exception&) {
      bgr.release();
    }
    if (bgr.cols == camera.width_px && bgr.rows == camera.height_px) return bgr;
    why = "its image data did not decode";
  }
  diagnostics.warn(WarningKind::kBadRecord,
                   where + ": a frame of camera " + camera.name + " (" + camera_size + ") not decoded: " + why);
  return {};
}

}  // namespace terrascope
