#pragma once
// The blob formats of the map file (core/store/map_store.hpp): voxel blocks, a node's color-mesh
// colors and node textures. Every blob is a zstd frame of byte-shuffled records (the k-th
// byte of every record together, so that the slowly varying bytes of neighbouring records
// compress), little-endian; textures may also be PNG images. Decoding checks sizes and
// throws ParseError naming `what` on a damaged blob.

#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "core/terrain/ground_mesh.hpp"
#include "core/terrain/node_texture.hpp"
#include "core/terrain/voxel_map.hpp"

namespace terrascope {

using Blob = std::vector<std::uint8_t>;

// `bytes` as records of `record_size` bytes, shuffled, each shuffled plane optionally
// delta-coded along rows of `row_length` records (0: no delta), then zstd at `level`.
Blob pack_records(std::span<const std::uint8_t> bytes, std::size_t record_size, std::size_t row_length, int level);
// The inverse, for a blob that must hold exactly `records` records (what the row that holds the
// blob says, or the fixed size of its kind): a frame that claims any other size is refused
// before anything is allocated, so a few bytes cannot ask for gigabytes.
std::vector<std::uint8_t> unpack_records(std::span<const std::uint8_t> blob, std::size_t record_size,
                                         std::size_t row_length, std::size_t records, std::string_view what);

// Voxels: key, first point, intensity, first-seen time, color, quality, class (41 bytes each).
inline constexpr std::size_t kVoxelRecordBytes = 41;
// The most voxels one block may hold: a node's 128 × 128 columns full to the flag map window's
// height (256 voxels), 172 MB decoded. A count above it is a damaged or forged row.
inline constexpr std::int64_t kMaxVoxelsPerBlock = std::int64_t{128} * 128 * 256;
Blob encode_voxels(std::span<const ColoredVoxel> voxels);
// A block whose row says it holds `count` voxels (ParseError when the count is out of range or
// the blob holds any other number).
std::vector<ColoredVoxel> decode_voxels(std::span<const std::uint8_t> blob, std::int64_t count, std::string_view what);

// A node's color-mesh vertex colors (RGB + quality per cell).
Blob encode_node_colors(const GroundNode& node);
// Sets the colors of `node` from a blob, where they are better than the node's own.
void decode_node_colors(std::span<const std::uint8_t> blob, GroundNode& node, std::string_view what);

enum class TextureCodec : std::uint8_t {
  kZstd = 1,  // X, R, G, B planes, row deltas, zstd
  kPng = 2,   // an 8-bit RGBA PNG, A = quality (OpenCV / libpng)
};
std::string_view codec_name(TextureCodec codec);
Blob encode_texture(std::span<const std::uint32_t> texels, TextureCodec codec);
std::vector<std::uint32_t> decode_texture(std::span<const std::uint8_t> blob, TextureCodec codec, std::string_view what);

}  // namespace terrascope
