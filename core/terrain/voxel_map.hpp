#pragma once
// The PDB (paper §3.3, docs/architecture.md §4): the colored voxel map of everything that is not
// ground. A voxel keeps the position of its first point, the color of its best camera view,
// its first-seen time and its class; voxels are chunked by the MDB node key so that the voxel
// map and the ground mesh page together.

#include <cstdint>
#include <span>
#include <unordered_map>
#include <vector>

#include "core/geometry/node_key.hpp"
#include "core/geometry/voxel_key.hpp"

namespace terrascope {

enum class VoxelClass : std::uint8_t { kUnknown = 0, kGround = 1, kNonground = 2 };

struct ColoredVoxel {
  VoxelKey key;
  float x_m = 0.0F;  // world ENU position of the first point
  float y_m = 0.0F;
  float z_m = 0.0F;
  float intensity = 0.0F;
  std::int64_t stamp_ns = 0;  // first seen
  std::uint8_t r = 0, g = 0, b = 0;
  std::uint8_t color_quality = 0;  // 0: no camera saw it (r, g, b meaningless); else 1–255, higher is better
  VoxelClass cls = VoxelClass::kUnknown;
};

struct VoxelChunk {
  NodeKey key;
  std::vector<ColoredVoxel> voxels;  // in the order they were registered
  std::uint64_t revision = 0;        // increases with every change
  bool dirty = false;                // changed since VoxelMap::take_dirty() last listed it
};

class VoxelMap {
 public:
  void add(const ColoredVoxel& v);
  void add(std::span<const ColoredVoxel> voxels);

  const std::unordered_map<NodeKey, VoxelChunk, NodeKeyHash>& chunks() const { return chunks_; }
  const VoxelChunk* find(NodeKey k) const;
  std::size_t size() const { return size_; }
  // Chunks changed since the last call, in no particular order.
  std::vector<NodeKey> take_dirty();
  // Drops a chunk from memory (the terrain store keeps it); returns its voxels.
  std::vector<ColoredVoxel> remove(NodeKey k);
  std::size_t memory_bytes() const;

 private:
  std::unordered_map<NodeKey, VoxelChunk, NodeKeyHash> chunks_;
  std::vector<NodeKey> dirty_;
  std::size_t size_ = 0;
  VoxelChunk* last_ = nullptr;  // the chunk add() touched last (addresses are stable)
};

}  // namespace terrascope
