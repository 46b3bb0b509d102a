// Eq. 2 indices, first-point-wins registration and the counters, checked against values
// worked out by hand.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core/base/error.hpp"
#include "core/terrain/flag_map.hpp"

namespace terrascope {
namespace {

// A small window, μ = 0.25 m so that voxel faces are exact in binary floating point:
// w = 4, d = 3, h = 2 → 8 × 6 × 4 voxels, x' ∈ [−1, 1), y' ∈ [−0.75, 0.75), z' ∈ [−0.5, 0.5).
FlagMapConfig small_config() {
  FlagMapConfig c;
  c.voxel_size_m = 0.25;
  c.half_extent_x = 4;
  c.half_extent_y = 3;
  c.half_extent_z = 2;
  c.shift_distance_xy_m = 0.5;
  c.shift_distance_z_m = 0.25;
  return c;
}

TEST(FlagMap, Eq2IndexOfTheCentreAndTheCorners) {
  const FlagMap map(small_config());
  // v = (2w·2h)·⌊y'/μ + d⌋ + 2h·⌊x'/μ + w⌋ + ⌊z'/μ + h⌋ = 32·iy + 4·ix + iz
  EXPECT_EQ(map.window_index({0.0, 0.0, 0.0}), 32u * 3 + 4u * 4 + 2);    // 114
  EXPECT_EQ(map.window_index({-1.0, -0.75, -0.5}), 0u);                  // the first voxel
  EXPECT_EQ(map.window_index({0.99, 0.74, 0.49}), 32u * 5 + 4u * 7 + 3);  // 191 = 8whd − 1
}

TEST(FlagMap, Eq2IndexOfNegativeCoordinates) {
  const FlagMap map(small_config());
  // x' = −0.1: ⌊−0.4 + 4⌋ = 3; y' = −0.3: ⌊−1.2 + 3⌋ = 1; z' = −0.01: ⌊−0.04 + 2⌋ = 1.
  EXPECT_EQ(map.window_index({-0.1, -0.3, -0.01}), 32u * 1 + 4u * 3 + 1);  // 45
  // x' = −0.26: ⌊−1.04 + 4⌋ = 2 (not 3: floor, not truncation toward zero).
  EXPECT_EQ(map.window_index({-0.26, 0.0, 0.0}), 32u * 3 + 4u * 2 + 2);
}

TEST(FlagMap, PointsExactlyOnVoxelFacesBelongToTheUpperVoxel) {
  const FlagMap map(small_config());
  // x' = 0.25 → ⌊1 + 4⌋ = 5, y' = 0.5 → ⌊2 + 3⌋ = 5, z' = 0.25 → ⌊1 + 2⌋ = 3.
  EXPECT_EQ(map.window_index({0.25, 0.5, 0.25}), 32u * 5 + 4u * 5 + 3);
  // x' = −0.25 → ⌊−1 + 4⌋ = 3, and just below the face → 2.
  EXPECT_EQ(map.window_index({-0.25, 0.0, 0.0}), 32u * 3 + 4u * 3 + 2);
  EXPECT_EQ(map.window_index({-0.2500001, 0.0, 0.0}), 32u * 3 + 4u * 2 + 2);
}

TEST(FlagMap, WindowEdgeIsHalfOpen) {
  const FlagMap map(small_config());
  EXPECT_TRUE(map.window_index({-1.0, 0.0, 0.0}).has_value());   // x' = −wμ is the first voxel
  EXPECT_FALSE(map.window_index({1.0, 0.0, 0.0}).has_value());   // x' = +wμ is outside
  EXPECT_FALSE(map.window_index({-1.0000001, 0.0, 0.0}).has_value());
  EXPECT_TRUE(map.window_index({0.0, 0.7499, 0.0}).has_value());
  EXPECT_FALSE(map.window_index({0.0, 0.75, 0.0}).has_value());
  EXPECT_FALSE(map.window_index({0.0, 0.0, 0.5}).has_value());
  EXPECT_TRUE(map.window_index({0.0, 0.0, -0.5}).has_value());
  EXPECT_FALSE(map.window_index({std::nan(""), 0.0, 0.0}).has_value());
}

TEST(FlagMap, KeysAreFloorOfWorldOverVoxelSize) {
  FlagMapConfig c;  // μ = 0.1
  const FlagMap map(c);
  EXPECT_EQ(map.key_of({0.05, -0.05, 1.23}), (VoxelKey{0, -1, 12}));
  EXPECT_EQ(map.key_of({-10.01, 10.01, -0.15}), (VoxelKey{-101, 100, -2}));
}

TEST(FlagMap, SecondPointInTheSameVoxelIsRejectedAndTheFirstIsKept) {
  FlagMap map(small_config());
  std::vector<NewVoxel> out;
  const std::vector<LidarPoint> pts = {{0.30F, 0.10F, 0.05F, 0.5F},   // voxel (1, 0, 0)
                                       {0.45F, 0.20F, 0.20F, 0.9F},   // same voxel
                                       {-0.30F, 0.10F, 0.05F, 0.1F}};  // voxel (−2, 0, 0)
  map.insert(pts, Eigen::Isometry3d::Identity(), 42, out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].key, (VoxelKey{1, 0, 0}));
  EXPECT_FLOAT_EQ(out[0].x_m, 0.30F);  // the first point represents the voxel
  EXPECT_FLOAT_EQ(out[0].intensity, 0.5F);
  EXPECT_EQ(out[0].stamp_ns, 42);
  EXPECT_EQ(out[1].key, (VoxelKey{-2, 0, 0}));
  EXPECT_EQ(map.counters().points_seen, 3u);
  EXPECT_EQ(map.counters().new_voxels, 2u);
  EXPECT_EQ(map.counters().redundant, 1u);
  EXPECT_EQ(map.counters().points_outside, 0u);
  EXPECT_TRUE(map.test({1, 0, 0}));
  EXPECT_FALSE(map.test({2, 0, 0}));

  // A later sweep through the same voxel adds nothing.
  out.clear();
  map.insert(std::vector<LidarPoint>{{0.26F, 0.01F, 0.01F, 1.0F}}, Eigen::Isometry3d::Identity(), 43, out);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(map.counters().redundant, 2u);
}

TEST(FlagMap, PointsOutsideTheWindowAndNonFinitePointsAreCounted) {
  FlagMap map(small_config());
  std::vector<NewVoxel> out;
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<LidarPoint> pts = {{1.0F, 0.0F, 0.0F, 0.0F},
                                       {0.0F, 0.0F, -0.6F, 0.0F},
                                       {std::nanf(""), 0.0F, 0.0F, 0.0F},
                                       {inf, 0.0F, 0.0F, 0.0F},
                                       {0.0F, 0.0F, 0.0F, 0.0F}};
  map.insert(pts, Eigen::Isometry3d::Identity(), 0, out);
  EXPECT_EQ(map.counters().points_outside, 4u);
  EXPECT_EQ(map.counters().new_voxels, 1u);
}

TEST(FlagMap, InsertAppliesTheTransformRelativeToTheCentre) {
  // Centre L_0 = (2, −1, 0.5) m = key (8, −4, 2) at μ = 0.25. T: yaw 90° then (2.5, −1, 0.5).
  FlagMap map(small_config(), VoxelKey{8, -4, 2});
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(2.5, -1.0, 0.5);
  std::vector<NewVoxel> out;
  // p = (0.2, 0.3, 0.1) → R·p = (−0.3, 0.2, 0.1) → world (2.2, −0.8, 0.6) → key (8, −4, 2).
  map.insert(std::vector<LidarPoint>{{0.2F, 0.3F, 0.1F, 0.0F}}, T, 0, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].key, (VoxelKey{8, -4, 2}));
  EXPECT_NEAR(out[0].x_m, 2.2, 1e-6);
  EXPECT_NEAR(out[0].y_m, -0.8, 1e-6);
  EXPECT_NEAR(out[0].z_m, 0.6, 1e-6);
}

TEST(FlagMap, DefaultWindowIsThePapersSize) {
  const FlagMap map(FlagMapConfig{});
  // ±76.8 m × ±76.8 m × ±12.8 m of 0.1 m voxels: 1536 · 1536 · 256 bits = 72 MiB.
  EXPECT_EQ(map.voxel_count_capacity(), 1536ull * 1536 * 256);
  EXPECT_EQ(map.memory_bytes(), 1536ull * 1536 * 256 / 8);
}

TEST(FlagMap, InvalidConfigIsAConfigError) {
  FlagMapConfig c;
  c.voxel_size_m = 0.0;
  EXPECT_THROW(FlagMap{c}, ConfigError);
  c = FlagMapConfig{};
  c.half_extent_z = -1;
  EXPECT_THROW(FlagMap{c}, ConfigError);
  c = FlagMapConfig{};
  c.shift_distance_xy_m = 100.0;  // beyond the window
  EXPECT_THROW(FlagMap{c}, ConfigError);
}

}  // namespace
}  // namespace terrascope
