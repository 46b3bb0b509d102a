// Window shifts: toroidal addressing clears exactly the slabs that leave the window.

#include <gtest/gtest.h>

#include <vector>

#include "core/terrain/flag_map.hpp"

namespace terrascope {
namespace {

// μ = 1 m, w = 4, d = 3, h = 2: keys x ∈ [c−4, c+4), y ∈ [c−3, c+3), z ∈ [c−2, c+2).
FlagMapConfig unit_config() {
  FlagMapConfig c;
  c.voxel_size_m = 1.0;
  c.half_extent_x = 4;
  c.half_extent_y = 3;
  c.half_extent_z = 2;
  c.shift_distance_xy_m = 2.0;
  c.shift_distance_z_m = 1.0;
  return c;
}

std::vector<VoxelKey> window_keys(const VoxelKey& c, const FlagMapConfig& cfg) {
  std::vector<VoxelKey> keys;
  for (int y = c.y - cfg.half_extent_y; y < c.y + cfg.half_extent_y; ++y) {
    for (int x = c.x - cfg.half_extent_x; x < c.x + cfg.half_extent_x; ++x) {
      for (int z = c.z - cfg.half_extent_z; z < c.z + cfg.half_extent_z; ++z) keys.push_back({x, y, z});
    }
  }
  return keys;
}

bool in_box(const VoxelKey& k, const VoxelKey& c, const FlagMapConfig& cfg) {
  return k.x >= c.x - cfg.half_extent_x && k.x < c.x + cfg.half_extent_x && k.y >= c.y - cfg.half_extent_y &&
         k.y < c.y + cfg.half_extent_y && k.z >= c.z - cfg.half_extent_z && k.z < c.z + cfg.half_extent_z;
}

TEST(FlagMap, ShiftClearsOnlyLeavingSlabs) {
  const FlagMapConfig cfg = unit_config();
  const VoxelKey old_c{10, -7, 3};
  FlagMap map(cfg, old_c);
  for (const VoxelKey& k : window_keys(old_c, cfg)) ASSERT_TRUE(map.test_and_set(k));
  ASSERT_EQ(map.popcount(), 8u * 6 * 4);

  const VoxelKey new_c{12, -8, 4};  // +2 in x, −1 in y, +1 in z
  map.recenter(new_c);
  EXPECT_EQ(map.center(), new_c);
  // The overlap of the two windows is (8−2) · (6−1) · (4−1) = 90 voxels: those stay set.
  EXPECT_EQ(map.popcount(), 90u);
  for (const VoxelKey& k : window_keys(new_c, cfg)) {
    EXPECT_EQ(map.test(k), in_box(k, old_c, cfg)) << k.x << "," << k.y << "," << k.z;
  }
  // Keys entering the window reuse the toroidal slots of those that left: they are free now.
  std::size_t entering = 0;
  for (const VoxelKey& k : window_keys(new_c, cfg)) {
    if (!in_box(k, old_c, cfg)) {
      EXPECT_TRUE(map.test_and_set(k));
      ++entering;
    }
  }
  EXPECT_EQ(entering, 8u * 6 * 4 - 90);
  EXPECT_EQ(map.popcount(), 8u * 6 * 4);
}

TEST(FlagMap, ShiftBackAndForthAcrossNegativeKeys) {
  const FlagMapConfig cfg = unit_config();
  FlagMap map(cfg, VoxelKey{0, 0, 0});
  ASSERT_TRUE(map.test_and_set({-4, -3, -2}));  // the first voxel of the window
  ASSERT_TRUE(map.test_and_set({3, 2, 1}));     // the last
  map.recenter({-1, 0, 0});                     // x = 3 leaves, x = −5 enters
  EXPECT_TRUE(map.test({-4, -3, -2}));
  EXPECT_FALSE(map.test({3, 2, 1}));  // outside now
  EXPECT_FALSE(map.test({-5, -3, -2}));
  map.recenter({0, 0, 0});  // x = 3 re-enters clear: its bit was dropped when it left
  EXPECT_FALSE(map.test({3, 2, 1}));
  EXPECT_TRUE(map.test({-4, -3, -2}));
}

TEST(FlagMap, ShiftFartherThanTheWindowClearsEverything) {
  const FlagMapConfig cfg = unit_config();
  FlagMap map(cfg, VoxelKey{0, 0, 0});
  for (const VoxelKey& k : window_keys({0, 0, 0}, cfg)) map.test_and_set(k);
  map.recenter({100, 0, 0});
  EXPECT_EQ(map.popcount(), 0u);
}

TEST(FlagMap, ShiftPolicyRecentresOnTheSensorBeyondTheDistance) {
  FlagMap map(unit_config(), VoxelKey{0, 0, 0});
  EXPECT_FALSE(map.maybe_shift({1.5, 0.5, 0.5}));  // 1.58 m < 2 m, 0.5 m < 1 m
  EXPECT_EQ(map.counters().shifts, 0u);
  EXPECT_TRUE(map.maybe_shift({1.5, 1.5, 0.2}));  // 2.12 m ≥ 2 m
  EXPECT_EQ(map.center(), (VoxelKey{1, 1, 0}));
  EXPECT_TRUE(map.maybe_shift({1.5, 1.5, 1.3}));  // up 1.1 m ≥ 1 m (centre z = 0)
  EXPECT_EQ(map.center(), (VoxelKey{1, 1, 1}));
  EXPECT_EQ(map.counters().shifts, 2u);
}

}  // namespace
}  // namespace terrascope
