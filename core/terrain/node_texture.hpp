#pragma once
// The TDB (paper §3.4, docs/architecture.md §4): every MDB node owns a texture of 512 × 512 XRGB
// texels, 4 × 4 per 0.1 m cell. A texel's R, G, B are the color of its best camera observation
// so far and X (the high byte) that observation's quality, 0 for a texel no camera has seen.
//
// Texel (tx, ty) of node k covers the node-local square [tx, tx + 1) × [ty, ty + 1) · cell/4,
// the node's square being [k.x, k.x + 1) × [k.y, k.y + 1) · 128 · cell in world ENU metres;
// rows run north (texel row ty = 0 is the node's south edge).

#include <cstdint>
#include <optional>
#include <unordered_map>
#include <vector>

#include "core/geometry/node_key.hpp"

namespace terrascope {

inline constexpr int kTexelsPerCell = 4;
inline constexpr int kTextureSide = kNodeCells * kTexelsPerCell;  // 512
inline constexpr int kTextureTexels = kTextureSide * kTextureSide;
inline constexpr std::size_t kTextureBytes = static_cast<std::size_t>(kTextureTexels) * 4;  // 1 MiB

constexpr std::uint32_t pack_texel(std::uint8_t quality, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  return (std::uint32_t{quality} << 24) | (std::uint32_t{r} << 16) | (std::uint32_t{g} << 8) | std::uint32_t{b};
}
constexpr std::uint8_t texel_quality(std::uint32_t t) { return static_cast<std::uint8_t>(t >> 24); }
constexpr std::uint8_t texel_r(std::uint32_t t) { return static_cast<std::uint8_t>(t >> 16); }
constexpr std::uint8_t texel_g(std::uint32_t t) { return static_cast<std::uint8_t>(t >> 8); }
constexpr std::uint8_t texel_b(std::uint32_t t) { return static_cast<std::uint8_t>(t); }

struct NodeTexture {
  NodeKey key;
  std::vector<std::uint32_t> texels;  // kTextureTexels, row-major (ty outer); 0 = unmapped
  std::uint64_t revision = 0;         // increases with every paint that changed a texel
  std::int64_t updated_ns = 0;        // the time of the images of the last change

  explicit NodeTexture(NodeKey k) : key(k), texels(kTextureTexels, 0U) {}
};

// Texels a camera has seen (quality > 0).
std::size_t observed_texels(const NodeTexture& texture);

class TextureDatabase {
 public:
  NodeTexture& get_or_create(NodeKey k);
  const NodeTexture* find(NodeKey k) const;
  NodeTexture* find(NodeKey k);
  // Adds a texture (one read back from the terrain store); replaces one of the same key.
  NodeTexture& insert(NodeTexture texture);
  // Drops a texture from memory (the terrain store keeps it); returns it.
  std::optional<NodeTexture> remove(NodeKey k);
  const std::unordered_map<NodeKey, NodeTexture, NodeKeyHash>& textures() const { return textures_; }
  std::size_t size() const { return textures_.size(); }
  std::size_t texel_bytes() const { return textures_.size() * kTextureBytes; }  // the raw XRGB texels
  std::size_t memory_bytes() const { return textures_.size() * (kTextureBytes + sizeof(NodeTexture)); }

 private:
  std::unordered_map<NodeKey, NodeTexture, NodeKeyHash> textures_;
};

}  // namespace terrascope
