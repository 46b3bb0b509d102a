#include "core/base/image_header.hpp"

#include <cstdint>
#include <cstring>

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

std::optional<ImageHeader> read_jpeg_header(std::span<const std::byte> jpeg, std::string& why) {
  if (jpeg.size() < 2 || u8(jpeg, 0) != 0xFF || u8(jpeg, 1) != 0xD8) {
    why = "not a JPEG (no start-of-image marker)";
    return std::nullopt;
  }
  std::optional<ImageHeader> header;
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
      header = ImageHeader{.width_px = be16(jpeg, at + 5),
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

std::optional<ImageHeader> read_png_header(std::span<const std::byte> png, std::string& why) {
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (png.size() < 8 || std::memcmp(png.data(), kSignature, 8) != 0) {
    why = "not a PNG (no PNG signature)";
    return std::nullopt;
  }
  if (png.size() < 24 || std::memcmp(png.data() + 12, "IHDR", 4) != 0) {
    why = "its first chunk is not IHDR";
    return std::nullopt;
  }
  const auto be32 = [&](std::size_t at) {
    return std::uint32_t{static_cast<unsigned char>(png[at])} << 24 | std::uint32_t{static_cast<unsigned char>(png[at + 1])} << 16 |
           std::uint32_t{static_cast<unsigned char>(png[at + 2])} << 8 | std::uint32_t{static_cast<unsigned char>(png[at + 3])};
  };
  const std::uint32_t width = be32(16), height = be32(20);
  if (width == 0 || height == 0 || width > 0x7FFFFFFFU || height > 0x7FFFFFFFU) {
    why = "its header gives a size of " + std::to_string(width) + " × " + std::to_string(height) + " pixels";
    return std::nullopt;
  }
  return ImageHeader{.width_px = static_cast<int>(width), .height_px = static_cast<int>(height), .components = 0,
                     .precision_bits = png.size() > 24 ? static_cast<int>(static_cast<unsigned char>(png[24])) : 0};
}

}  // namespace terrascope
