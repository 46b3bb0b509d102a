#pragma once
// The MDB (paper §3.4, docs/architecture.md §4): the ground as a grid of nodes of 128 × 128 cells.
// Each cell owns one vertex whose height is the top ground voxel in the cell; cells never seen
// are holes. The mesh joins vertex centres; the strip between two nodes is drawn from both
// nodes' border vertices (by the node on the lower-x / lower-y side), so neighbours meet
// without cracks.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <unordered_map>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/grid.hpp"
#include "core/geometry/node_key.hpp"
#include "core/terrain/voxel_map.hpp"

namespace terrascope {

inline constexpr int kNodeCellCount = kNodeCells * kNodeCells;
inline constexpr int kBlockCells = 16;  // a block is 16 × 16 cells
inline constexpr int kBlocksPerSide = kNodeCells / kBlockCells;

// Least-squares sums of a block's measured vertices, (dx, dy) from the block centre in metres:
// a plane through them costs O(1) however many vertices the block has.
struct PlaneSums {
  double n = 0, sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, syy = 0, sxz = 0, syz = 0;
};

// The triangles of one grid quad with corner heights a (x, y), b (x + 1, y), c (x, y + 1) and
// d (x + 1, y + 1), NaN for a hole, as the MDB draws it: with four corners, split along the
// diagonal of the smaller height difference (follows kerbs); with three, their one triangle;
// triangles rising more than max_rise left open. Corners are numbered a 0, b 1, c 2, d 3;
// triangles are counter-clockwise seen from +z. Returns how many it wrote to `out` (0–2).
int quad_triangles(float a, float b, float c, float d, float max_rise, std::array<std::array<int, 3>, 2>& out);

struct GroundMeshConfig {
  double cell_size_m = GridConfig{}.cell_size_m();  // the voxel size
  int max_gap_fill_cells = 2;        // holes up to this wide between measured vertices are filled
  double max_triangle_rise_m = 0.5;  // steeper triangles (≈ 79° over a cell) are left open
};

struct GroundNode {
  NodeKey key;
  // Per cell, row-major (y outer), index cell_index_in_node(). Only cells marked measured
  // hold a height, and only cells with color_quality > 0 a color: the arrays are not
  // initialised, so a new node touches (and page-faults in) only the memory of the cells it
  // gets: a node is ~130 KiB, and much of it stays untouched at the map's edge. When a vertex
  // was first seen is its first ground voxel's time (in `voxels`, and in the terrain store).
  std::unique_ptr<float[]> height_m;                   // the top ground voxel's height
  std::unique_ptr<std::array<std::uint8_t, 3>[]> rgb;  // color-mesh vertex color (RGB)
  std::vector<std::uint8_t> color_quality;             // 0: no color yet (zeroed: 16 KiB)
  std::vector<std::uint64_t> measured_bits;            // one bit per cell (zeroed: 2 KiB)
  std::vector<PlaneSums> block_sums;                   // per 16 × 16 block, row-major (4.5 KiB)
  std::vector<ColoredVoxel> voxels;                    // every ground voxel of the node (for stores, exports)
  int measured_cells = 0;
  std::int64_t created_ns = 0;
  std::uint64_t revision = 0;        // increases with every change
  std::uint64_t shape_revision = 0;  // increases when a vertex height changes (not its color)
  bool dirty = false;                // changed since GroundMesh::take_dirty() last listed it

  explicit GroundNode(NodeKey k);
  bool measured(int cell) const {
    const auto c = static_cast<std::size_t>(cell);
    return (measured_bits[c >> 6] >> (c & 63)) & 1U;
  }
  // The height of a cell, NaN for a hole.
  float height_or_nan(int cell) const;
};

// One node's triangle mesh for display and export: its own vertices and the border vertices of
// its +x, +y and +x+y neighbours that close the strip between them.
struct NodeMesh {
  NodeKey key;
  std::vector<Eigen::Vector3f> positions_m;         // world ENU
  std::vector<std::array<std::uint8_t, 4>> colors;  // RGBA; A = 0 where no camera saw the vertex
  std::vector<std::uint32_t> indices;               // triangles, counter-clockwise seen from +z
  std::vector<std::int32_t> cell_x, cell_y;         // the global cell of each vertex
};

class GroundMesh {
 public:
  explicit GroundMesh(GroundMeshConfig config = {});

  // Registers a ground voxel: creates its node if needed, raises the cell's vertex when the
  // voxel is the cell's new top. Returns the node.
  GroundNode& add(const ColoredVoxel& v);
  // Offers a color observation for a cell's vertex; kept if better than the one it has.
  void offer_color(CellKey c, std::array<std::uint8_t, 3> rgb, std::uint8_t quality);

  // The measured height of a cell, or nothing for a hole / a cell outside every node.
  std::optional<float> height(CellKey c) const;
  // The measured height, or one interpolated across a gap of at most max_gap_fill_cells
  // between measured cells along x or y (never further).
  std::optional<float> filled_height(CellKey c) const;
  std::optional<std::array<std::uint8_t, 4>> color(CellKey c) const;  // A = 255
  // The color a mesh vertex shows: its own, else an adjacent vertex's (gap-filled vertices).
  std::optional<std::array<std::uint8_t, 4>> vertex_color(CellKey c) const;

  const GroundNode* find(NodeKey k) const;
  GroundNode* find(NodeKey k);
  const std::unordered_map<NodeKey, GroundNode, NodeKeyHash>& nodes() const { return nodes_; }
  std::vector<NodeKey> take_dirty();  // nodes changed since the last call
  // Drops a node from memory (the terrain store keeps its voxels and colors); returns it.
  std::optional<GroundNode> remove(NodeKey k);
  // For code that edits a node's arrays directly: bumps its revision and lists it as dirty.
  void mark_changed(GroundNode& node);

  NodeMesh build_mesh(NodeKey k) const;
  // filled_height() of the cells of node k and a border of `border` cells around it, row-major
  // from the south-west: out[(ly + border)·side + lx + border] for lx, ly ∈ [−border, 128 +
  // border), side = 128 + 2·border; `hole` where filled_height() has none. Reads each node's
  // arrays directly (filled_height() costs hash lookups per cell).
  void height_grid(NodeKey k, int border, std::span<float> out, float hole) const;
  Eigen::Vector2f cell_center_m(CellKey c) const;
  CellKey cell_of(float x_m, float y_m) const;
  const GroundMeshConfig& config() const { return config_; }
  std::size_t memory_bytes() const;

 private:
  GroundMeshConfig config_;
  std::unordered_map<NodeKey, GroundNode, NodeKeyHash> nodes_;  // node addresses are stable
  std::vector<NodeKey> dirty_;
  GroundNode* last_ = nullptr;  // the node add() touched last
};

}  // namespace terrascope
