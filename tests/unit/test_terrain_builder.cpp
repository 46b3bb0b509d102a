// The terrain stage: PDB colors from images with a known pattern, the best view, and bad
// input (no voxels, a camera that projects nowhere, an unusable image) — counted, reported,
// and processing goes on.

#include <cmath>
#include <memory>
#include <numbers>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "core/terrain/terrain_builder.hpp"

namespace terrascope {
namespace {

constexpr int kW = 200, kH = 100;

// A camera looking along the LiDAR's +x (camera z = lidar x, x = −lidar y, y = −lidar z),
// f = 100 px, principal point at the image centre, `back_m` behind the LiDAR.
CameraCalibration forward_camera(double back_m) {
  CameraCalibration cam;
  cam.name = "test";
  cam.width_px = kW;
  cam.height_px = kH;
  cam.K << 100, 0, 99.5, 0, 100, 49.5, 0, 0, 1;
  Eigen::Matrix3d R;
  R << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  cam.T_cam_lidar.linear() = R;
  cam.T_cam_lidar.translation() = R * Eigen::Vector3d(back_m, 0, 0);  // camera centre at x = −back
  return cam;
}

// Pixel (u, v) holds RGB (u, v, 77): a pattern whose bilinear samples are known exactly.
cv::Mat pattern_image() {
  cv::Mat bgr(kH, kW, CV_8UC3);
  for (int v = 0; v < kH; ++v) {
    for (int u = 0; u < kW; ++u)
      bgr.at<cv::Vec3b>(v, u) = cv::Vec3b(77, static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(u));
  }
  return bgr;
}

cv::Mat uniform_image(std::uint8_t r, std::uint8_t g, std::uint8_t b) {
  return cv::Mat(kH, kW, CV_8UC3, cv::Scalar(b, g, r));
}

Trajectory still_trajectory() {
  Trajectory t;
  for (std::int64_t ms = 0; ms <= 1000; ms += 100) t.append(ms * 1'000'000, Eigen::Isometry3d::Identity());
  return t;
}

NewVoxel voxel_at(double x, double y, double z) {
  NewVoxel v;
  v.key = {static_cast<std::int32_t>(std::floor(x / 0.1)), static_cast<std::int32_t>(std::floor(y / 0.1)),
           static_cast<std::int32_t>(std::floor(z / 0.1))};
  v.x_m = static_cast<float>(x), v.y_m = static_cast<float>(y), v.z_m = static_cast<float>(z);
  v.stamp_ns = 500'000'000;
  return v;
}

// Ground 1.8 m under the LiDAR, and one voxel 3.7 m above it, 10 m ahead, whose projection
// into forward_camera(0) is (u, v) = (−10·y + 99.5, −10·z + 49.5) = (42.25, 30.5).
BatchRegistration scene() {
  BatchRegistration r;
  for (double y = -9.95; y < 10; y += 0.1) {
    for (double x = -9.95; x < 15; x += 0.1) r.voxels.push_back(voxel_at(x, y, -1.8));
  }
  r.voxels.push_back(voxel_at(10.0, 5.725, 1.9));
  r.T_world_lidar = Eigen::Isometry3d::Identity();
  return r;
}

SensorBatch batch_with(std::vector<CameraCalibration> cameras, std::vector<cv::Mat> images) {
  auto rig = std::make_shared<RigCalibration>();
  rig->cameras = std::move(cameras);
  SensorBatch batch;
  batch.stamp_ns = 500'000'000;
  batch.rig = rig;
  for (std::size_t i = 0; i < images.size(); ++i) {
    batch.images.push_back(CameraImage{static_cast<int>(i), 500'000'000, images[i]});
  }
  return batch;
}

const ColoredVoxel* find_in_pdb(const TerrainBuilder& t, VoxelKey k) {
  for (const auto& [key, chunk] : t.pdb().chunks()) {
    for (const ColoredVoxel& v : chunk.voxels) {
      if (v.key == k) return &v;
    }
  }
  return nullptr;
}

TEST(TerrainBuilder, VoxelColorIsTheBilinearSampleOfItsProjection) {
  TerrainBuilder terrain;
  const BatchRegistration r = scene();
  const TerrainBatchStats stats =
      terrain.add(batch_with({forward_camera(0)}, {pattern_image()}), r, still_trajectory());
  EXPECT_EQ(stats.nonground, 1U);
  EXPECT_EQ(stats.ground, r.voxels.size() - 1);
  const ColoredVoxel* v = find_in_pdb(terrain, r.voxels.back().key);
  ASSERT_NE(v, nullptr);
  EXPECT_GT(v->color_quality, 0);
  EXPECT_EQ(v->r, 42);  // 42.25
  EXPECT_EQ(v->g, 31);  // 30.5 rounds up
  EXPECT_EQ(v->b, 77);
  EXPECT_EQ(v->cls, VoxelClass::kNonground);
  EXPECT_EQ(v->stamp_ns, 500'000'000);
}

TEST(TerrainBuilder, TheCloserCameraWins) {
  const BatchRegistration r = scene();
  {
    TerrainBuilder terrain;  // camera 1 stands 5 m behind camera 0: camera 0 is closer
    terrain.add(
        batch_with({forward_camera(0), forward_camera(5)}, {uniform_image(200, 0, 0), uniform_image(0, 0, 200)}), r,
        still_trajectory());
    const ColoredVoxel* v = find_in_pdb(terrain, r.voxels.back().key);
    ASSERT_NE(v, nullptr);
    EXPECT_EQ(v->r, 200);
    EXPECT_EQ(v->b, 0);
  }
  {
    TerrainBuilder terrain;  // the same two, listed the other way round
    terrain.add(
        batch_with({forward_camera(5), forward_camera(0)}, {uniform_image(0, 0, 200), uniform_image(200, 0, 0)}), r,
        still_trajectory());
    const ColoredVoxel* v = find_in_pdb(terrain, r.voxels.back().key);
    ASSERT_NE(v, nullptr);
    EXPECT_EQ(v->r, 200);
  }
}

TEST(TerrainBuilder, ACameraThatProjectsNowhereColorsNothingAndIsVisible) {
  CameraCalibration backwards = forward_camera(0);
  backwards.T_cam_lidar = backwards.T_cam_lidar * Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ());
  TerrainBuilder terrain;
  const BatchRegistration r = scene();
  // Keep only what lies ahead of the LiDAR (x > 0.5 m), which the turned camera cannot see.
  BatchRegistration ahead;
  for (const NewVoxel& v : r.voxels) {
    if (v.x_m > 0.5F) ahead.voxels.push_back(v);
  }
  ahead.T_world_lidar = Eigen::Isometry3d::Identity();
  const TerrainBatchStats stats = terrain.add(batch_with({backwards}, {pattern_image()}), ahead, still_trajectory());
  EXPECT_EQ(stats.colored, 0U);
  EXPECT_EQ(stats.uncolored, ahead.voxels.size());
  EXPECT_EQ(stats.images_used, 1U);
  EXPECT_EQ(terrain.camera_batches(), 1U);
  const auto& by_camera = terrain.colored_by_camera();
  EXPECT_TRUE(by_camera.empty() || by_camera[0] == 0U);
  EXPECT_EQ(terrain.pdb().size(), stats.nonground);  // registered all the same
}

TEST(TerrainBuilder, UnusableImagesAreCountedAndTheVoxelsStillRegister) {
  Diagnostics diagnostics;
  TerrainBuilder terrain;
  const BatchRegistration r = scene();
  SensorBatch batch = batch_with({forward_camera(0)}, {cv::Mat(10, 10, CV_8UC3, cv::Scalar(1, 2, 3))});
  batch.images.push_back(CameraImage{0, 500'000'000, cv::Mat()});        // a corrupt file decodes to nothing
  batch.images.push_back(CameraImage{7, 500'000'000, pattern_image()});  // a camera the rig does not have
  const TerrainBatchStats stats = terrain.add(batch, r, still_trajectory(), &diagnostics);
  EXPECT_EQ(stats.images_skipped, 3U);
  EXPECT_EQ(diagnostics.count(WarningKind::kUnusableImage), 3U);
  EXPECT_EQ(stats.colored, 0U);
  EXPECT_EQ(stats.ground + stats.nonground, r.voxels.size());
  EXPECT_EQ(terrain.pdb().size(), 1U);
}

TEST(TerrainBuilder, ABatchWithoutVoxelsChangesNothing) {
  TerrainBuilder terrain;
  const TerrainBatchStats stats = terrain.add(batch_with({}, {}), BatchRegistration{}, still_trajectory());
  EXPECT_EQ(stats.ground + stats.nonground + stats.colored, 0U);
  EXPECT_EQ(terrain.pdb().size(), 0U);
  EXPECT_TRUE(terrain.mdb().nodes().empty());
}

TEST(TerrainBuilder, TheColorMeshKeepsEachVertexsBestView) {
  TerrainBuilder terrain;
  terrain.add(batch_with({forward_camera(0)}, {uniform_image(10, 120, 30)}), scene(), still_trajectory());
  // A vertex 8 m ahead (on the ground 1.8 m down: inside the image) has the colour; one
  // behind the camera has none.
  const CellKey ahead = terrain.mdb().cell_of(8.05F, 0.05F);
  const CellKey behind = terrain.mdb().cell_of(-5.05F, 0.05F);
  ASSERT_TRUE(terrain.mdb().color(ahead));
  EXPECT_EQ(*terrain.mdb().color(ahead), (std::array<std::uint8_t, 4>{10, 120, 30, 255}));
  EXPECT_TRUE(terrain.mdb().height(behind));
  EXPECT_FALSE(terrain.mdb().color(behind));

  // A later batch without new voxels: a camera 4 m further ahead sees the vertex closer and
  // repaints it; a camera farther back than the first does not, and paints only the vertices
  // near the LiDAR that neither saw (ground closer than 3.6 m is below camera 0's image).
  const TerrainBatchStats closer = terrain.add(batch_with({forward_camera(-4)}, {uniform_image(200, 50, 50)}),
                                               BatchRegistration{}, still_trajectory());
  EXPECT_GT(closer.vertices_painted, 0U);
  EXPECT_EQ(*terrain.mdb().color(ahead), (std::array<std::uint8_t, 4>{200, 50, 50, 255}));
  const TerrainBatchStats farther =
      terrain.add(batch_with({forward_camera(3)}, {uniform_image(0, 0, 0)}), BatchRegistration{}, still_trajectory());
  EXPECT_GT(farther.vertices_painted, 0U);
  EXPECT_EQ(*terrain.mdb().color(ahead), (std::array<std::uint8_t, 4>{200, 50, 50, 255}));
  const CellKey near = terrain.mdb().cell_of(2.05F, 0.05F);
  ASSERT_TRUE(terrain.mdb().color(near));
  EXPECT_EQ(*terrain.mdb().color(near), (std::array<std::uint8_t, 4>{0, 0, 0, 255}));
}

}  // namespace
}  // namespace terrascope
