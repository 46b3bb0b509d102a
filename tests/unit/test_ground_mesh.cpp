// The MDB: node keys, vertex heights from known voxels, hole filling, and crack-free strips.

#include <cmath>
#include <map>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/terrain/ground_mesh.hpp"

namespace terrascope {
namespace {

ColoredVoxel ground_voxel(std::int32_t cx, std::int32_t cy, std::int32_t kz, float z_m, std::int64_t t = 0) {
  ColoredVoxel v;
  v.key = {cx, cy, kz};
  v.x_m = static_cast<float>((cx + 0.5) * 0.1);
  v.y_m = static_cast<float>((cy + 0.5) * 0.1);
  v.z_m = z_m;
  v.stamp_ns = t;
  v.cls = VoxelClass::kGround;
  return v;
}

TEST(NodeKey, FloorsNegativeCoordinates) {
  EXPECT_EQ(node_of(CellKey{0, 0}), (NodeKey{0, 0}));
  EXPECT_EQ(node_of(CellKey{127, 127}), (NodeKey{0, 0}));
  EXPECT_EQ(node_of(CellKey{128, -1}), (NodeKey{1, -1}));
  EXPECT_EQ(node_of(CellKey{-128, -129}), (NodeKey{-1, -2}));
  EXPECT_EQ(cell_index_in_node(CellKey{-1, -1}), 127 * 128 + 127);  // the node's last cell
  EXPECT_EQ(cell_index_in_node(CellKey{130, 5}), 5 * 128 + 2);
  // x = 12.8 m is the first cell of node 1; x = −0.05 m the last of node −1.
  GroundMesh mdb;
  EXPECT_EQ(node_of(mdb.cell_of(12.8F, 0.0F)), (NodeKey{1, 0}));
  EXPECT_EQ(node_of(mdb.cell_of(-0.05F, 0.0F)), (NodeKey{-1, 0}));
}

TEST(GroundMesh, VertexHeightIsTheTopGroundVoxelOfItsCell) {
  GroundMesh mdb;
  mdb.add(ground_voxel(3, 4, 2, 0.23F, 100));
  mdb.add(ground_voxel(3, 4, 4, 0.41F, 200));  // higher: the vertex follows it
  mdb.add(ground_voxel(3, 4, 1, 0.12F, 300));  // lower: ignored
  ASSERT_TRUE(mdb.height({3, 4}));
  EXPECT_FLOAT_EQ(*mdb.height({3, 4}), 0.41F);
  const GroundNode* node = mdb.find({0, 0});
  ASSERT_NE(node, nullptr);
  EXPECT_EQ(node->measured_cells, 1);
  ASSERT_EQ(node->voxels.size(), 3U);  // every ground voxel is kept, the first with the vertex's first-seen time
  EXPECT_EQ(node->voxels[0].stamp_ns, 100);
  EXPECT_FALSE(mdb.height({3, 5}));    // a hole stays a hole
  EXPECT_FALSE(mdb.height({500, 500}));
}

TEST(GroundMesh, HeightGridIsFilledHeightAcrossNodeBorders) {
  // Sparse cells around the corner of four nodes: measured ones, gaps of 1–3 holes, and holes
  // with nothing near; the grid of node (0, 0) with a 2-cell border reads all four nodes.
  GroundMesh mdb;
  for (std::int32_t y = -6; y < 134; ++y) {
    for (std::int32_t x = -6; x < 134; ++x) {
      if ((x * 7 + y * 13) % 5 == 0 || (x % 4 == 0 && y % 3 == 0)) {
        mdb.add(ground_voxel(x, y, 0, 0.01F * static_cast<float>((x * 31 + y * 17) % 23)));
      }
    }
  }
  constexpr int kBorder = 2, kSide = kNodeCells + 2 * kBorder;
  std::vector<float> grid(kSide * kSide);
  mdb.height_grid({0, 0}, kBorder, grid, -99.0F);
  std::size_t filled = 0, holes = 0;
  for (int ly = -kBorder; ly < kNodeCells + kBorder; ++ly) {
    for (int lx = -kBorder; lx < kNodeCells + kBorder; ++lx) {
      const float g = grid[static_cast<std::size_t>((ly + kBorder) * kSide + lx + kBorder)];
      const auto want = mdb.filled_height({lx, ly});
      ASSERT_EQ(g, want.value_or(-99.0F)) << lx << ", " << ly;
      filled += want && !mdb.height({lx, ly}) ? 1U : 0U;
      holes += want ? 0U : 1U;
    }
  }
  EXPECT_GT(filled, 1000U);  // the scene exercises the gap filling…
  EXPECT_GT(holes, 100U);    // …and leaves holes
}

TEST(GroundMesh, NodesAppearWhenAVoxelFallsOutsideTheExistingOnes) {
  GroundMesh mdb;
  mdb.add(ground_voxel(10, 10, 0, 0.0F));
  mdb.add(ground_voxel(20, 100, 0, 0.0F));
  EXPECT_EQ(mdb.nodes().size(), 1U);
  mdb.add(ground_voxel(-1, 10, 0, 0.0F));
  mdb.add(ground_voxel(128, 128, 0, 0.0F));
  EXPECT_EQ(mdb.nodes().size(), 3U);
  EXPECT_NE(mdb.find({-1, 0}), nullptr);
  EXPECT_NE(mdb.find({1, 1}), nullptr);
  const auto dirty = mdb.take_dirty();
  EXPECT_EQ(dirty.size(), 3U);
  EXPECT_TRUE(mdb.take_dirty().empty());
}

TEST(GroundMesh, GapsOfUpToTwoCellsAreFilledLinearlyNotWider) {
  GroundMesh mdb;
  mdb.add(ground_voxel(10, 0, 1, 0.10F));
  mdb.add(ground_voxel(13, 0, 4, 0.40F));  // cells 11 and 12 are a gap of two
  mdb.add(ground_voxel(20, 0, 1, 0.10F));
  mdb.add(ground_voxel(24, 0, 1, 0.10F));  // 21–23: a gap of three
  ASSERT_TRUE(mdb.filled_height({11, 0}));
  EXPECT_NEAR(*mdb.filled_height({11, 0}), 0.20F, 1e-6);  // 0.1 + (0.4 − 0.1)·1/3
  EXPECT_NEAR(*mdb.filled_height({12, 0}), 0.30F, 1e-6);
  EXPECT_FALSE(mdb.filled_height({22, 0}));
  EXPECT_FALSE(mdb.filled_height({21, 0}));
  EXPECT_FALSE(mdb.filled_height({11, 1}));  // nothing measured on either side along y
}

TEST(GroundMesh, NeighbouringNodesShareTheirBorderVerticesExactly) {
  // Two nodes side by side, fully measured with a tilted plane.
  GroundMesh mdb;
  auto z = [](int cx, int cy) { return static_cast<float>(0.013 * cx - 0.007 * cy); };
  for (int cy = 0; cy < 128; ++cy) {
    for (int cx = 0; cx < 256; ++cx) mdb.add(ground_voxel(cx, cy, 0, z(cx, cy)));
  }
  const NodeMesh a = mdb.build_mesh({0, 0});
  const NodeMesh b = mdb.build_mesh({1, 0});
  std::map<std::pair<int, int>, Eigen::Vector3f> b_vertices;
  for (std::size_t i = 0; i < b.positions_m.size(); ++i) b_vertices[{b.cell_x[i], b.cell_y[i]}] = b.positions_m[i];
  int shared = 0;
  for (std::size_t i = 0; i < a.positions_m.size(); ++i) {
    if (a.cell_x[i] != 128) continue;
    ++shared;
    const auto it = b_vertices.find({a.cell_x[i], a.cell_y[i]});
    ASSERT_NE(it, b_vertices.end());
    EXPECT_EQ(a.positions_m[i], it->second);  // bit-identical: no crack
  }
  EXPECT_EQ(shared, 128);
  // A: 127 rows (its top row has no +y neighbour) of 128 quads — 127 inside the node and the
  // strip quad whose right corners are B's column 0; 2 triangles each.
  EXPECT_EQ(a.indices.size(), 3U * 2U * 127U * 128U);
  // B has no +x neighbour: 127 × 127 quads.
  EXPECT_EQ(b.indices.size(), 3U * 2U * 127U * 127U);
  // Every vertex sits at its cell centre.
  EXPECT_FLOAT_EQ(a.positions_m[0].x(), 0.05F);
  EXPECT_FLOAT_EQ(a.positions_m[0].y(), 0.05F);
}

TEST(GroundMesh, AStrayHighVertexLeavesAHoleNotACurtain) {
  GroundMesh mdb;
  for (int cy = 0; cy < 5; ++cy) {
    for (int cx = 0; cx < 5; ++cx) mdb.add(ground_voxel(cx, cy, 0, 0.0F));
  }
  mdb.add(ground_voxel(2, 2, 25, 2.5F));       // a wall voxel taken for ground
  ASSERT_FLOAT_EQ(*mdb.height({2, 2}), 2.5F);  // the vertex is its cell's top ground voxel…
  const NodeMesh m = mdb.build_mesh({0, 0});
  // …but no triangle rises to it. Each of its 4 quads splits along the diagonal that avoids
  // it (the smaller height difference), so it touches one triangle per quad: 4 × 4 × 2 − 4.
  EXPECT_EQ(m.indices.size(), 3U * (32U - 4U));
  for (const std::uint32_t i : m.indices) EXPECT_LT(m.positions_m[i].z(), 1.0F);
}

TEST(GroundMesh, BlockSumsFollowTheVertexHeights) {
  GroundMesh mdb;
  // Block (1, 0) of node (0, 0) holds cells x 16…31, y 0…15; its centre is cell 24 (x) / 8 (y).
  mdb.add(ground_voxel(16, 0, 1, 0.10F));
  mdb.add(ground_voxel(31, 15, 3, 0.30F));
  mdb.add(ground_voxel(31, 15, 5, 0.50F));  // raises that vertex: the sums follow
  mdb.add(ground_voxel(31, 15, 2, 0.20F));  // lower: ignored
  const PlaneSums& b = mdb.find({0, 0})->block_sums[1];
  EXPECT_DOUBLE_EQ(b.n, 2.0);
  EXPECT_NEAR(b.sz, 0.60, 1e-6);
  // Cell 16 is 7.5 cells left of the centre, cell 31 7.5 right: dx = ∓0.75 m, dy = ∓0.75 m.
  EXPECT_NEAR(b.sx, 0.0, 1e-12);
  EXPECT_NEAR(b.sxx, 2 * 0.75 * 0.75, 1e-12);
  EXPECT_NEAR(b.sxz, -0.75 * 0.10 + 0.75 * 0.50, 1e-6);
  EXPECT_NEAR(b.syz, -0.75 * 0.10 + 0.75 * 0.50, 1e-6);
  EXPECT_DOUBLE_EQ(mdb.find({0, 0})->block_sums[0].n, 0.0);
}

TEST(GroundMesh, TrianglesFaceUp) {
  GroundMesh mdb;
  for (int cy = 0; cy < 4; ++cy) {
    for (int cx = 0; cx < 4; ++cx) mdb.add(ground_voxel(cx, cy, 0, 0.01F * static_cast<float>(cx * cy)));
  }
  const NodeMesh m = mdb.build_mesh({0, 0});
  ASSERT_EQ(m.indices.size(), 3U * 2U * 9U);
  for (std::size_t t = 0; t < m.indices.size(); t += 3) {
    const Eigen::Vector3f& p0 = m.positions_m[m.indices[t]];
    const Eigen::Vector3f& p1 = m.positions_m[m.indices[t + 1]];
    const Eigen::Vector3f& p2 = m.positions_m[m.indices[t + 2]];
    EXPECT_GT((p1 - p0).cross(p2 - p0).z(), 0.0F);
  }
}

}  // namespace
}  // namespace terrascope
