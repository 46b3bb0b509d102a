#pragma once
// The size an image file says it has, read from its header before anything decodes it — so an
// image claiming 65535 × 65535 pixels is refused without the gigabytes a decoder would
// allocate for it. JPEG: the frame header (SOFn) after the markers before it; PNG: the IHDR
// chunk, which must come first.

#include <cstddef>
#include <optional>
#include <span>
#include <string>

namespace terrascope {

struct ImageHeader {
  int width_px = 0, height_px = 0;
  int components = 0;  // JPEG: 1 grey, 3 colour, 4 CMYK; PNG: 0 (not read)
  int precision_bits = 0;
};

// The JPEG's frame header, or nothing with the reason in `why`: not a JPEG (no start-of-image
// marker), a marker segment running past the end, a scan or the end of the image before any
// frame header, two frame headers, a size of 0 (a height defined later by a DNL marker, which
// no decoder here supports), or a frame header that is too short.
std::optional<ImageHeader> read_jpeg_header(std::span<const std::byte> jpeg, std::string& why);

// The PNG's IHDR, or nothing with the reason in `why`: no PNG signature, no IHDR chunk first,
// a size of 0 or beyond 2^31 − 1 a side (the PNG specification's own limit).
std::optional<ImageHeader> read_png_header(std::span<const std::byte> png, std::string& why);

}  // namespace terrascope
