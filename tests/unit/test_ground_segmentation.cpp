// Ground segmentation on hand-built scenes whose classes are known by construction: every
// voxel of a ground surface is ground; every voxel of an object more than 0.3 m above the
// ground under it is nonground (the object's lowest layers share voxels with the ground and
// are left out of the assertions).

#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "core/base/error.hpp"
#include "core/terrain/ground_mesh.hpp"
#include "core/terrain/ground_segmentation.hpp"

namespace terrascope {
namespace {

constexpr double kMu = 0.1;

struct Scene {
  std::vector<NewVoxel> voxels;
  std::vector<int> truth;  // 1 ground, 0 nonground, −1 not asserted

  void add(double x, double y, double z, int cls) {
    NewVoxel v;
    v.key = {static_cast<std::int32_t>(std::floor(x / kMu)), static_cast<std::int32_t>(std::floor(y / kMu)),
             static_cast<std::int32_t>(std::floor(z / kMu))};
    v.x_m = static_cast<float>(x), v.y_m = static_cast<float>(y), v.z_m = static_cast<float>(z);
    voxels.push_back(v);
    truth.push_back(cls);
  }
  // The ground z = f(x, y), one voxel per cell, over [x0, x1) × [y0, y1).
  void ground(double x0, double x1, double y0, double y1, const std::function<double(double, double)>& f) {
    for (double y = y0 + kMu / 2; y < y1; y += kMu) {
      for (double x = x0 + kMu / 2; x < x1; x += kMu) add(x, y, f(x, y), 1);
    }
  }
  // The faces of a box standing on the ground at height base (the parts a LiDAR would hit),
  // sampled every voxel; voxels within 0.3 m of the base are not asserted.
  void box(double x0, double x1, double y0, double y1, double base, double top) {
    for (double z = base + kMu / 2; z < top; z += kMu) {
      const int cls = z - base > 0.3 ? 0 : -1;
      for (double x = x0 + kMu / 2; x < x1; x += kMu) add(x, y0 + kMu / 2, z, cls), add(x, y1 - kMu / 2, z, cls);
      for (double y = y0 + kMu / 2; y < y1; y += kMu) add(x0 + kMu / 2, y, z, cls), add(x1 - kMu / 2, y, z, cls);
    }
    for (double y = y0 + kMu / 2; y < y1; y += kMu) {
      for (double x = x0 + kMu / 2; x < x1; x += kMu) add(x, y, top, 0);
    }
  }
};

struct Outcome {
  std::size_t ground_as_nonground = 0;
  std::size_t nonground_as_ground = 0;
  std::size_t ground = 0;
  std::size_t nonground = 0;
};

Outcome score(const Scene& s, const std::vector<VoxelClass>& classes) {
  Outcome o;
  for (std::size_t i = 0; i < classes.size(); ++i) {
    const bool said_ground = classes[i] == VoxelClass::kGround;
    if (s.truth[i] == 1) {
      ++o.ground;
      if (!said_ground) ++o.ground_as_nonground;
    } else if (s.truth[i] == 0) {
      ++o.nonground;
      if (said_ground) ++o.nonground_as_ground;
    }
  }
  return o;
}

std::vector<VoxelClass> classify(const Scene& s, GroundMethod method, const GroundMesh* mdb = nullptr) {
  GroundSegmentationConfig config;
  config.method = method;
  GroundSegmenter segmenter(config);
  return segmenter.classify(s.voxels, Eigen::Vector3d(0.0, 0.0, 1.8), mdb);
}

TEST(GroundSegmentation, FlatPlaneWithABoxBothMethods) {
  Scene s;
  s.ground(-15, 15, -15, 15, [](double, double) { return 0.02; });
  s.box(3, 7.5, -1, 1, 0.0, 1.5);  // a car-sized box
  for (const GroundMethod m : {GroundMethod::kGlobalHistogram, GroundMethod::kLocalHistogram}) {
    const Outcome o = score(s, classify(s, m));
    EXPECT_EQ(o.ground_as_nonground, 0U) << static_cast<int>(m);
    EXPECT_EQ(o.nonground_as_ground, 0U) << static_cast<int>(m);
    EXPECT_GT(o.nonground, 1000U);
  }
}

TEST(GroundSegmentation, FifteenDegreeSlopeIsGroundForTheLocalMethodOnly) {
  const double slope = std::tan(15.0 * std::numbers::pi / 180.0);
  Scene s;
  s.ground(-15, 15, -15, 15, [&](double x, double) { return slope * x; });
  s.box(4, 6, -1, 1, slope * 4, slope * 4 + 2.0);  // a box on the slope, its base at the low side
  const Outcome local = score(s, classify(s, GroundMethod::kLocalHistogram));
  EXPECT_EQ(local.ground_as_nonground, 0U);
  // The box's faces on its high side are within 0.3 m of the slope above its base: only the
  // voxels more than 0.3 m above the slope under them are checked.
  std::size_t above_slope_as_ground = 0;
  const std::vector<VoxelClass> classes = classify(s, GroundMethod::kLocalHistogram);
  for (std::size_t i = 0; i < s.voxels.size(); ++i) {
    if (s.truth[i] != 0) continue;
    if (static_cast<double>(s.voxels[i].z_m) - slope * static_cast<double>(s.voxels[i].x_m) > 0.3 &&
        classes[i] == VoxelClass::kGround)
      ++above_slope_as_ground;
  }
  EXPECT_EQ(above_slope_as_ground, 0U);
  // The paper's method has one height range per batch: on a slope that rises 8 m the range
  // widens to the whole slope and swallows the box standing on it (why the local variant is
  // the default).
  const Outcome global = score(s, classify(s, GroundMethod::kGlobalHistogram));
  EXPECT_GT(global.nonground_as_ground, global.nonground / 2);
}

TEST(GroundSegmentation, TwentyCentimetreKerbKeepsRoadAndSidewalkGround) {
  Scene s;
  s.ground(-15, 15, -15, 15, [](double, double y) { return y < 3.0 ? 0.0 : 0.2; });
  s.box(-2, 0, 5, 7, 0.2, 2.0);  // a kiosk on the sidewalk
  const Outcome o = score(s, classify(s, GroundMethod::kLocalHistogram));
  EXPECT_EQ(o.ground_as_nonground, 0U);
  EXPECT_EQ(o.nonground_as_ground, 0U);
}

TEST(GroundSegmentation, GroundUnderAnOverhangingRoofStaysGround) {
  // Seen in one batch: the ground runs under a roof slab 3 m up.
  Scene s;
  s.ground(-15, 15, -15, 15, [](double, double) { return 0.0; });
  for (double y = 2.05; y < 8; y += kMu) {
    for (double x = 2.05; x < 8; x += kMu) s.add(x, y, 3.05, 0);
  }
  const Outcome o = score(s, classify(s, GroundMethod::kLocalHistogram));
  EXPECT_EQ(o.ground_as_nonground, 0U);
  EXPECT_EQ(o.nonground_as_ground, 0U);
}

TEST(GroundSegmentation, ARoofSeenAloneAboveMappedGroundIsNotGround) {
  // Batch 1 maps the ground; batch 2 brings only the roof slab over it (the ground under it
  // is already registered, so none of it is new). The patches under the roof continue the MDB.
  Scene ground;
  ground.ground(-15, 15, -15, 15, [](double, double) { return 0.0; });
  GroundMesh mdb;
  for (const NewVoxel& v : ground.voxels) {
    ColoredVoxel c;
    c.key = v.key, c.x_m = v.x_m, c.y_m = v.y_m, c.z_m = v.z_m, c.cls = VoxelClass::kGround;
    mdb.add(c);
  }
  Scene roof;
  for (double y = 2.05; y < 8; y += kMu) {
    for (double x = 2.05; x < 8; x += kMu) roof.add(x, y, 3.05, 0);
  }
  const Outcome with_mdb = score(roof, classify(roof, GroundMethod::kLocalHistogram, &mdb));
  EXPECT_EQ(with_mdb.nonground_as_ground, 0U);
  // Without the MDB the slab is the lowest thing in its patches and looks like ground.
  const Outcome without = score(roof, classify(roof, GroundMethod::kLocalHistogram, nullptr));
  EXPECT_GT(without.nonground_as_ground, roof.voxels.size() / 2);
}

TEST(GroundSegmentation, TreeCanopyAndTrunkAreNotGround) {
  Scene s;
  s.ground(-15, 15, -15, 15, [](double, double) { return 0.0; });
  const Eigen::Vector2d tree(6.0, 3.0);
  s.box(tree.x() - 0.15, tree.x() + 0.15, tree.y() - 0.15, tree.y() + 0.15, 0.0, 2.5);
  for (double z = 2.55; z < 6.5; z += kMu) {  // a canopy sphere of radius 2 around 4.5 m
    for (double y = tree.y() - 2; y < tree.y() + 2; y += kMu) {
      for (double x = tree.x() - 2; x < tree.x() + 2; x += kMu) {
        const double r = std::sqrt(std::pow(x - tree.x(), 2) + std::pow(y - tree.y(), 2) + std::pow(z - 4.5, 2));
        if (std::abs(r - 2.0) < kMu) s.add(x, y, z, 0);
      }
    }
  }
  const Outcome o = score(s, classify(s, GroundMethod::kLocalHistogram));
  EXPECT_EQ(o.ground_as_nonground, 0U);
  EXPECT_EQ(o.nonground_as_ground, 0U);
  EXPECT_GT(o.nonground, 2000U);
}

TEST(GroundSegmentation, AStrayReturnBelowTheRoadDoesNotTakeTheGroundAroundIt) {
  // A reflection 3 m under the road, alone in its patch: its neighbours must not follow it
  // (on the KITTI sample such a patch once carried a wrong plane along whole rows of patches).
  Scene s;
  s.ground(-15, 15, -15, 15, [](double, double) { return 0.0; });
  std::vector<NewVoxel> voxels;
  std::vector<int> truth;
  for (std::size_t i = 0; i < s.voxels.size(); ++i) {
    // Empty the patch [4.8, 6.4) × [4.8, 6.4) but for the stray return.
    if (s.voxels[i].x_m >= 4.8F && s.voxels[i].x_m < 6.4F && s.voxels[i].y_m >= 4.8F && s.voxels[i].y_m < 6.4F)
      continue;
    voxels.push_back(s.voxels[i]);
    truth.push_back(s.truth[i]);
  }
  s.voxels = voxels;
  s.truth = truth;
  s.add(5.55, 5.55, -3.0, -1);
  const Outcome o = score(s, classify(s, GroundMethod::kLocalHistogram));
  EXPECT_EQ(o.ground_as_nonground, 0U);
}

TEST(GroundSegmentation, EmptyBatchAndBadConfig) {
  GroundSegmenter segmenter;
  SegmentationStats stats;
  EXPECT_TRUE(segmenter.classify({}, Eigen::Vector3d::Zero(), nullptr, &stats).empty());
  EXPECT_EQ(stats.ground + stats.nonground, 0U);
  GroundSegmentationConfig bad;
  bad.patch_cells = 12;  // does not divide 128
  EXPECT_THROW(GroundSegmenter{bad}, ConfigError);
}

}  // namespace
}  // namespace terrascope
