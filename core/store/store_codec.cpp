#include "core/store/store_codec.hpp"

#include <cstring>
#include <optional>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <zstd.h>

#include "core/base/error.hpp"
#include "core/base/image_header.hpp"

namespace terrascope {
namespace {

template <typename T>
void put(std::uint8_t*& out, const T& v) {
  std::memcpy(out, &v, sizeof(T));
  out += sizeof(T);
}

template <typename T>
T get(const std::uint8_t*& in) {
  T v;
  std::memcpy(&v, in, sizeof(T));
  in += sizeof(T);
  return v;
}

// A PNG's size from its IHDR, read before the image is decoded, so that a header claiming a
// huge image is refused without allocating it.
bool png_header_is(std::span<const std::uint8_t> blob, int width, int height) {
  std::string why;
  const std::optional<ImageHeader> h = read_png_header(std::as_bytes(blob), why);
  return h && h->width_px == width && h->height_px == height;
}

}  // namespace

Blob pack_records(std::span<const std::uint8_t> bytes, std::size_t record_size, std::size_t row_length, int level) {
  const std::size_t n = record_size == 0 ? 0 : bytes.size() / record_size;
  std::vector<std::uint8_t> shuffled(n * record_size);
  for (std::size_t b = 0; b < record_size; ++b) {
    std::uint8_t* plane = shuffled.data() + b * n;
    for (std::size_t i = 0; i < n; ++i) plane[i] = bytes[i * record_size + b];
    if (row_length > 0) {
      for (std::size_t i = n; i-- > 0;) {
        if (i % row_length != 0) plane[i] = static_cast<std::uint8_t>(plane[i] - plane[i - 1]);
      }
    }
  }
  Blob out(ZSTD_compressBound(shuffled.size()));
  const std::size_t size = ZSTD_compress(out.data(), out.size(), shuffled.data(), shuffled.size(), level);
  if (ZSTD_isError(size)) throw Error(std::string("zstd compression failed: ") + ZSTD_getErrorName(size));
  out.resize(size);
  return out;
}

std::vector<std::uint8_t> unpack_records(std::span<const std::uint8_t> blob, std::size_t record_size,
                                         std::size_t row_length, std::size_t records, std::string_view what) {
  const unsigned long long raw = ZSTD_getFrameContentSize(blob.data(), blob.size());
  if (raw == ZSTD_CONTENTSIZE_ERROR || raw == ZSTD_CONTENTSIZE_UNKNOWN || record_size == 0) {
    throw ParseError(std::string(what) + ": not a valid compressed block (" + std::to_string(blob.size()) + " bytes)");
  }
  // Checked before allocating: the frame's own claim against what the block must hold.
  if (raw != static_cast<unsigned long long>(records) * record_size) {
    throw ParseError(std::string(what) + ": the compressed block claims " + std::to_string(raw) + " bytes, want " +
                     std::to_string(records) + " records of " + std::to_string(record_size));
  }
  std::vector<std::uint8_t> shuffled(raw);
  const std::size_t size = ZSTD_decompress(shuffled.data(), shuffled.size(), blob.data(), blob.size());
  if (ZSTD_isError(size) || size != raw) {
    throw ParseError(std::string(what) + ": damaged compressed block: " +
                     (ZSTD_isError(size) ? ZSTD_getErrorName(size) : "short"));
  }
  const std::size_t n = raw / record_size;
  std::vector<std::uint8_t> bytes(raw);
  for (std::size_t b = 0; b < record_size; ++b) {
    std::uint8_t* plane = shuffled.data() + b * n;
    if (row_length > 0) {
      for (std::size_t i = 0; i < n; ++i) {
        if (i % row_length != 0) plane[i] = static_cast<std::uint8_t>(plane[i] + plane[i - 1]);
      }
    }
    for (std::size_t i = 0; i < n; ++i) bytes[i * record_size + b] = plane[i];
  }
  return bytes;
}

Blob encode_voxels(std::span<const ColoredVoxel> voxels) {
  std::vector<std::uint8_t> bytes(voxels.size() * kVoxelRecordBytes);
  std::uint8_t* out = bytes.data();
  for (const ColoredVoxel& v : voxels) {
    put(out, v.key.x), put(out, v.key.y), put(out, v.key.z);
    put(out, v.x_m), put(out, v.y_m), put(out, v.z_m), put(out, v.intensity);
    put(out, v.stamp_ns);
    put(out, v.r), put(out, v.g), put(out, v.b), put(out, v.color_quality);
    put(out, static_cast<std::uint8_t>(v.cls));
  }
  return pack_records(bytes, kVoxelRecordBytes, 0, 3);
}

std::vector<ColoredVoxel> decode_voxels(std::span<const std::uint8_t> blob, std::int64_t count, std::string_view what) {
  if (count < 0 || count > kMaxVoxelsPerBlock) {
    throw ParseError(std::string(what) + ": a block of " + std::to_string(count) + " voxels (at most " +
                     std::to_string(kMaxVoxelsPerBlock) + ")");
  }
  const std::vector<std::uint8_t> bytes =
      unpack_records(blob, kVoxelRecordBytes, 0, static_cast<std::size_t>(count), what);
  std::vector<ColoredVoxel> voxels(bytes.size() / kVoxelRecordBytes);
  const std::uint8_t* in = bytes.data();
  for (ColoredVoxel& v : voxels) {
    v.key.x = get<std::int32_t>(in), v.key.y = get<std::int32_t>(in), v.key.z = get<std::int32_t>(in);
    v.x_m = get<float>(in), v.y_m = get<float>(in), v.z_m = get<float>(in), v.intensity = get<float>(in);
    v.stamp_ns = get<std::int64_t>(in);
    v.r = get<std::uint8_t>(in), v.g = get<std::uint8_t>(in), v.b = get<std::uint8_t>(in);
    v.color_quality = get<std::uint8_t>(in);
    const auto cls = get<std::uint8_t>(in);
    if (cls > static_cast<std::uint8_t>(VoxelClass::kNonground)) {
      throw ParseError(std::string(what) + ": voxel of unknown class " + std::to_string(cls));
    }
    v.cls = static_cast<VoxelClass>(cls);
  }
  return voxels;
}

Blob encode_node_colors(const GroundNode& node) {
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(kNodeCellCount) * 4);
  for (std::size_t i = 0; i < static_cast<std::size_t>(kNodeCellCount); ++i) {
    const std::uint8_t q = node.color_quality[i];
    bytes[i * 4] = q;
    if (q > 0) std::memcpy(&bytes[i * 4 + 1], node.rgb[i].data(), 3);
  }
  return pack_records(bytes, 4, kNodeCells, 3);
}

void decode_node_colors(std::span<const std::uint8_t> blob, GroundNode& node, std::string_view what) {
  const std::vector<std::uint8_t> bytes =
      unpack_records(blob, 4, kNodeCells, static_cast<std::size_t>(kNodeCellCount), what);
  for (std::size_t i = 0; i < static_cast<std::size_t>(kNodeCellCount); ++i) {
    const std::uint8_t q = bytes[i * 4];
    if (q <= node.color_quality[i]) continue;
    node.color_quality[i] = q;
    std::memcpy(node.rgb[i].data(), &bytes[i * 4 + 1], 3);
  }
}

std::string_view codec_name(TextureCodec codec) {
  switch (codec) {
    case TextureCodec::kZstd: return "zstd";
    case TextureCodec::kPng: return "png";
  }
  return "unknown";
}

Blob encode_texture(std::span<const std::uint32_t> texels, TextureCodec codec) {
  if (texels.size() != static_cast<std::size_t>(kTextureTexels)) throw Error("encode_texture: not a 512 x 512 texture");
  if (codec == TextureCodec::kZstd) {
    // Records of 4 bytes: B, G, R, X (little-endian XRGB); rows of 512 texels.
    const auto* bytes = reinterpret_cast<const std::uint8_t*>(texels.data());
    return pack_records({bytes, texels.size() * 4}, 4, kTextureSide, 3);
  }
  cv::Mat bgra(kTextureSide, kTextureSide, CV_8UC4);
  std::memcpy(bgra.data, texels.data(), texels.size() * 4);  // B, G, R, X = quality as alpha
  Blob out;
  if (!cv::imencode(".png", bgra, out, {cv::IMWRITE_PNG_COMPRESSION, 6})) throw Error("encode_texture: PNG encoding failed");
  return out;
}

std::vector<std::uint32_t> decode_texture(std::span<const std::uint8_t> blob, TextureCodec codec, std::string_view what) {
  std::vector<std::uint32_t> texels(kTextureTexels);
  if (codec == TextureCodec::kZstd) {
    const std::vector<std::uint8_t> bytes =
        unpack_records(blob, 4, kTextureSide, static_cast<std::size_t>(kTextureTexels), what);
    std::memcpy(texels.data(), bytes.data(), bytes.size());
    return texels;
  }
  if (codec != TextureCodec::kPng) throw ParseError(std::string(what) + ": unknown texture codec");
  if (!png_header_is(blob, kTextureSide, kTextureSide)) {
    throw ParseError(std::string(what) + ": not a 512 x 512 PNG (by its header)");
  }
  const cv::Mat image = cv::imdecode(cv::Mat(1, static_cast<int>(blob.size()), CV_8U, const_cast<std::uint8_t*>(blob.data())),
                                     cv::IMREAD_UNCHANGED);
  if (image.empty() || image.type() != CV_8UC4 || image.rows != kTextureSide || image.cols != kTextureSide) {
    throw ParseError(std::string(what) + ": not a 512 x 512 RGBA PNG texture");
  }
  std::memcpy(texels.data(), image.data, kTextureBytes);
  return texels;
}

}  // namespace terrascope
