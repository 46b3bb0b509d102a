// Fuzz target: arbitrary bytes as a map file's blobs, decoded as the store decodes them. The first
// byte picks the kind — a voxel block (its row's count in the next 4 bytes, little-endian), a
// node's colors, a zstd texture, a PNG texture — the rest is the blob. Each decode is a
// ParseError or exactly what its kind promises: the row's count of voxels of known classes, a
// 512 × 512 texture; and no blob can make it allocate more than its row allows (the memory
// limit of the fuzzing run catches that).
#include <cstdint>
#include <cstdlib>
#include <span>

#include "core/base/error.hpp"
#include "core/store/store_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace terrascope;
  if (size < 1) return 0;
  const std::span<const std::uint8_t> rest(data + 1, size - 1);
  try {
    switch (data[0] % 4) {
      case 0: {
        if (rest.size() < 4) return 0;
        const std::int64_t count = std::int64_t{rest[0]} | std::int64_t{rest[1]} << 8 | std::int64_t{rest[2]} << 16 |
                                   std::int64_t{rest[3]} << 24;
        const std::vector<ColoredVoxel> voxels = decode_voxels(rest.subspan(4), count, "fuzz");
        if (static_cast<std::int64_t>(voxels.size()) != count) std::abort();
        for (const ColoredVoxel& v : voxels) {
          if (v.cls != VoxelClass::kGround && v.cls != VoxelClass::kNonground && v.cls != VoxelClass::kUnknown) std::abort();
        }
        break;
      }
      case 1: {
        GroundNode node(NodeKey{0, 0});
        decode_node_colors(rest, node, "fuzz");
        break;
      }
      default: {
        const auto codec = data[0] % 4 == 2 ? TextureCodec::kZstd : TextureCodec::kPng;
        if (decode_texture(rest, codec, "fuzz").size() != static_cast<std::size_t>(kTextureTexels)) std::abort();
      }
    }
  } catch (const ParseError&) {
    // refused, as it should be
  }
  return 0;
}
