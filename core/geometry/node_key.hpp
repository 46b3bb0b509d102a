#pragma once
// The 2D key of a terrain node: (⌊x/12.8⌋, ⌊y/12.8⌋) for the default 0.1 m voxels, i.e. the
// voxel key's x and y divided by the 128 cells of a node side (docs/architecture.md §4). The MDB's
// ground nodes, the PDB's voxel chunks and the store's pages all use it.

#include <compare>
#include <cstddef>
#include <cstdint>
#include <functional>

#include "core/geometry/voxel_key.hpp"

namespace terrascope {

inline constexpr int kNodeCells = 128;  // cells (and vertices) per node side

constexpr std::int32_t floor_div(std::int32_t a, std::int32_t b) {
  const std::int32_t q = a / b;
  return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

struct NodeKey {
  std::int32_t x = 0;
  std::int32_t y = 0;

  friend auto operator<=>(const NodeKey&, const NodeKey&) = default;
};

// A ground cell in global cell coordinates: the voxel key's (x, y).
struct CellKey {
  std::int32_t x = 0;
  std::int32_t y = 0;

  friend auto operator<=>(const CellKey&, const CellKey&) = default;
};

// kNodeCells is a power of two: floor division is an arithmetic shift, the remainder a mask.
inline constexpr int kNodeShift = 7;
static_assert(1 << kNodeShift == kNodeCells);

constexpr NodeKey node_of(CellKey c) { return {c.x >> kNodeShift, c.y >> kNodeShift}; }
constexpr NodeKey node_of(const VoxelKey& k) { return node_of(CellKey{k.x, k.y}); }
// The cell's index inside its node, row-major (y outer): 0 … 128² − 1.
constexpr int cell_index_in_node(CellKey c) {
  return ((c.y & (kNodeCells - 1)) << kNodeShift) | (c.x & (kNodeCells - 1));
}
constexpr CellKey first_cell(NodeKey n) { return {n.x * kNodeCells, n.y * kNodeCells}; }

struct NodeKeyHash {
  std::size_t operator()(const NodeKey& k) const noexcept {
    const auto packed =
        (static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.x)) << 32) | static_cast<std::uint32_t>(k.y);
    return std::hash<std::uint64_t>{}(packed * 0x9E3779B97F4A7C15ULL);
  }
};

}  // namespace terrascope
