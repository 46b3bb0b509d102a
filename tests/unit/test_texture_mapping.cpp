// Texture mapping on the CPU (no GPU needed): Embree occlusion against voxels and the ground
// mesh, the CPU painter against a hand projection, and the terrain stage's texture jobs end to
// end — texels take the color of their projection, ground hidden behind a wall stays unmapped,
// unusable images paint nothing and are counted.

#include <cmath>
#include <memory>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "core/terrain/occlusion_scene.hpp"
#include "core/terrain/terrain_builder.hpp"
#include "core/export/texture_image.hpp"
#include "core/terrain/texture_painter_cpu.hpp"
#include "tests/support/texture_scene.hpp"

namespace terrascope {
namespace {

ColoredVoxel voxel(double x, double y, double z, VoxelClass cls = VoxelClass::kNonground) {
  ColoredVoxel v;
  v.key = {static_cast<std::int32_t>(std::floor(x / 0.1)), static_cast<std::int32_t>(std::floor(y / 0.1)),
           static_cast<std::int32_t>(std::floor(z / 0.1))};
  v.x_m = static_cast<float>(x), v.y_m = static_cast<float>(y), v.z_m = static_cast<float>(z);
  v.cls = cls;
  return v;
}

std::vector<NodeKey> all_nodes(const VoxelMap& pdb, const GroundMesh& mdb) {
  std::vector<NodeKey> keys;
  for (const auto& [k, c] : pdb.chunks()) keys.push_back(k);
  for (const auto& [k, n] : mdb.nodes()) keys.push_back(k);
  return keys;
}

TEST(OcclusionScene, AVoxelWallHidesWhatIsBehindItAndOnlyThat) {
  VoxelMap pdb;
  GroundMesh mdb;
  for (double y = -1.0; y <= 1.0; y += 0.1) {
    for (double z = 0.0; z <= 2.0; z += 0.1) pdb.add(voxel(5.0, y, z));
  }
  OcclusionScene scene;
  scene.update(all_nodes(pdb, mdb), pdb, mdb, {});
  EXPECT_EQ(scene.stats().spheres, pdb.size());
  EXPECT_FALSE(scene.clear({0, 0, 1}, {10, 0, 1}, 0.1F, 0.1F, 0.1F));   // through the wall
  EXPECT_TRUE(scene.clear({0, 3, 1}, {10, 3, 1}, 0.1F, 0.1F, 0.1F));    // beside it
  EXPECT_TRUE(scene.clear({0, 0, 3}, {10, 0, 3}, 0.1F, 0.1F, 0.1F));    // over it
  EXPECT_TRUE(scene.clear({0, 0, 1}, {4.5F, 0, 1}, 0.1F, 0.1F, 0.1F));  // stops short of it
  // The skips: a ray leaving the wall itself, and one ending at it (the camera housing).
  EXPECT_TRUE(scene.clear({5, 0, 1}, {0, 0, 1}, 0.2F, 0.2F, 0.1F));
  EXPECT_TRUE(scene.clear({0, 0, 1}, {5.1F, 0, 1}, 0.1F, 0.1F, 0.3F));
  EXPECT_TRUE(scene.clear({0, 0, 1}, {0, 0, 1}, 0.1F, 0.1F, 0.1F));  // zero length
}

TEST(OcclusionScene, BatchVoxelsAndGrowingChunksOccludeAfterTheNextUpdate) {
  VoxelMap pdb;
  GroundMesh mdb;
  pdb.add(voxel(20.0, 20.0, 20.0));  // a chunk elsewhere
  OcclusionScene scene;
  std::vector<ColoredVoxel> batch = {voxel(5.0, 0.0, 1.0)};
  std::vector<NodeKey> keys = {NodeKey{0, 0}, NodeKey{1, 1}};
  scene.update(keys, pdb, mdb, batch);
  EXPECT_FALSE(scene.clear({0, 0, 1}, {10, 0, 1}, 0.1F, 0.1F, 0.1F));
  scene.update(keys, pdb, mdb, {});  // the batch's voxels are not kept
  EXPECT_TRUE(scene.clear({0, 0, 1}, {10, 0, 1}, 0.1F, 0.1F, 0.1F));
  // A chunk that grows past a sealed block boundary (2048 voxels) and gets one more.
  for (int i = 0; i < 2100; ++i) pdb.add(voxel(1.0 + 0.1 * (i % 40), 6.0 + 0.1 * (i / 40), 0.5));
  pdb.add(voxel(5.0, 0.0, 1.0));
  scene.update(all_nodes(pdb, mdb), pdb, mdb, {});
  EXPECT_EQ(scene.stats().spheres, pdb.size());
  EXPECT_FALSE(scene.clear({0, 0, 1}, {10, 0, 1}, 0.1F, 0.1F, 0.1F));
  EXPECT_FALSE(scene.clear({2, 9, 2}, {2, 9, -1}, 0.1F, 0.1F, 0.1F));  // down through the sheet
}

TEST(OcclusionScene, AGroundRidgeHidesTheGroundBehindItButFlatGroundDoesNot) {
  VoxelMap pdb;
  GroundMesh mdb;
  auto ground = [](double x) { return std::abs(x - 8.0) < 1.0 ? 1.0 - std::abs(x - 8.0) : 0.0; };  // a 1 m ridge at x = 8
  for (double x = 0.05; x < 16.0; x += 0.1) {
    for (double y = 0.05; y < 4.0; y += 0.1) mdb.add(voxel(x, y, ground(x), VoxelClass::kGround));
  }
  OcclusionScene scene;
  scene.update(all_nodes(pdb, mdb), pdb, mdb, {});
  EXPECT_GT(scene.stats().triangles, 1000U);
  // From ground behind the ridge to a camera 1.7 m up in front of it: hidden.
  EXPECT_FALSE(scene.clear({12.05F, 2.05F, 0.1F}, {2.0F, 2.0F, 1.7F}, 0.0F, 0.5F, 0.3F));
  // Ground in front of the ridge, and ground behind it seen from above: visible.
  EXPECT_TRUE(scene.clear({5.05F, 2.05F, 0.1F}, {2.0F, 2.0F, 1.7F}, 0.0F, 0.5F, 0.3F));
  EXPECT_TRUE(scene.clear({12.05F, 2.05F, 0.1F}, {2.0F, 2.0F, 12.0F}, 0.0F, 0.5F, 0.3F));
}

// A camera 10 m straight above the node's centre looking down, image 200 × 200, f = 20 px:
// the texel centre (x, y) lands at u = 99.5 + 2·(x − 6.4), v = 99.5 − 2·(y − 6.4).
struct TopDown {
  PinholeIntrinsics k{20.0, 20.0, 99.5, 99.5, 200, 200};
  std::shared_ptr<TextureImages> images = std::make_shared<TextureImages>();
  TextureJob job;

  TopDown() {
    cv::Mat img(200, 200, CV_8UC3);
    for (int v = 0; v < 200; ++v) {
      for (int u = 0; u < 200; ++u) img.at<cv::Vec3b>(v, u) = cv::Vec3b(50, static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(u));
    }
    images->id = 1;
    images->bgr = {img};
    images->camera_index = {0};
    job = flat_job(images);
    Eigen::Matrix3d R;  // camera x = east, y = south, z = down
    R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
    job.views = {pinhole_view(0, k, R, {6.4, 6.4, 10.0})};
    job.range_m = 100.0F;
    for (std::uint32_t& m : job.visibility) m = 1U;
  }
};

TEST(CpuTexturePainter, TexelsTakeTheBilinearSampleOfTheirProjection) {
  TopDown scene;
  // Vertices (10…19, 10…19) hidden from the camera: the texels of their quads stay unmapped.
  for (int iy = 10; iy < 20; ++iy) {
    for (int ix = 10; ix < 20; ++ix) scene.job.visibility[static_cast<std::size_t>(job_vertex(ix, iy))] = 0U;
  }
  std::vector<std::uint32_t> texels(kTextureTexels, 0U);
  CpuTexturePainter painter(2);
  const std::size_t changed = painter.paint(scene.job, texels);
  std::size_t checked = 0, wrong = 0, painted = 0;
  for (int ty = 0; ty < kTextureSide; ++ty) {
    for (int tx = 0; tx < kTextureSide; ++tx) {
      const std::uint32_t t = texels[static_cast<std::size_t>(ty * kTextureSide + tx)];
      painted += texel_quality(t) > 0 ? 1U : 0U;
      const float x = (static_cast<float>(tx) + 0.5F) * 0.025F, y = (static_cast<float>(ty) + 0.5F) * 0.025F;
      const float u = 99.5F + 2.0F * (x - 6.4F), v = 99.5F - 2.0F * (y - 6.4F);
      const float fx = (static_cast<float>(tx) + 0.5F) / 4.0F - 0.5F, fy = (static_cast<float>(ty) + 0.5F) / 4.0F - 0.5F;
      const bool hidden_quad = std::floor(fx) >= 9 && std::floor(fx) <= 19 && std::floor(fy) >= 9 && std::floor(fy) <= 19;
      if (std::floor(fx) >= 10 && std::floor(fx) + 1 <= 19 && std::floor(fy) >= 10 && std::floor(fy) + 1 <= 19) {
        EXPECT_EQ(t, 0U) << tx << ", " << ty;
        continue;
      }
      if (hidden_quad) continue;  // a corner hidden: depends on the triangle
      ++checked;
      // The pattern is linear, so its bilinear sample is (u, v) itself, rounded.
      wrong += texel_r(t) != static_cast<int>(std::floor(u + 0.5F)) || texel_g(t) != static_cast<int>(std::floor(v + 0.5F)) ||
               texel_b(t) != 50;
      const float d = std::sqrt((x - 6.4F) * (x - 6.4F) + (y - 6.4F) * (y - 6.4F) + 100.0F);
      const float r = std::hypot(u - 99.5F, v - 99.5F) / scene.job.views[0].corner_radius_px;
      wrong += std::abs(texel_quality(t) - texel_view_quality(d, r, 10.0F / d)) > 1;
    }
  }
  EXPECT_EQ(changed, painted);
  EXPECT_GT(checked, 250000U);
  EXPECT_EQ(wrong, 0U);
}

TEST(CpuTexturePainter, SimilarObservationsBlendMuchWorseOnesAreIgnored) {
  TopDown scene;
  std::vector<std::uint32_t> texels(kTextureTexels, 0U);
  CpuTexturePainter painter(1);
  painter.paint(scene.job, texels);
  const std::size_t i = 256 * kTextureSide + 256;  // near the centre: u, v ≈ (99.5, 99.5)
  const std::uint32_t first = texels[i];
  const int q = texel_quality(first);
  ASSERT_GT(q, 0);
  // The same view again over a texel now holding (0, 0, 0) at the same quality: the average.
  texels[i] = pack_texel(static_cast<std::uint8_t>(q), 0, 0, 0);
  painter.paint(scene.job, texels);
  EXPECT_EQ(texel_r(texels[i]), (texel_r(first) * q + q) / (2 * q));  // (0·q + c·q + q) / 2q
  EXPECT_EQ(texel_quality(texels[i]), q);
  // A texel holding a far better observation (4q > 3·255 fails) is left alone.
  texels[i] = pack_texel(255, 1, 2, 3);
  if (4 * q < 3 * 255) {
    painter.paint(scene.job, texels);
    EXPECT_EQ(texels[i], pack_texel(255, 1, 2, 3));
  }
  // A malformed job paints nothing.
  TextureJob bad = scene.job;
  bad.views[0].corner_radius_px = 0.0F;
  std::vector<std::uint32_t> untouched(kTextureTexels, 0U);
  EXPECT_EQ(painter.paint(bad, untouched), 0U);
  bad = scene.job;
  bad.heights.pop_back();
  EXPECT_EQ(painter.paint(bad, untouched), 0U);
}

// The terrain stage: a camera at the LiDAR looking along +x, 1.8 m above flat ground, f = 100
// px on a 200 × 100 image whose pixel (u, v) holds RGB (u, v, 77), so the ground point (x, y)
// must show (⌊u + ½⌋, ⌊v + ½⌋, 77) with u = 99.5 − 100·y/x, v = 49.5 + 180/x. A 0.9 m wall of
// nonground voxels stands at x = 8 for |y| ≤ 1.
constexpr int kW = 200, kH = 100;

CameraCalibration forward_camera(bool looking_up = false) {
  CameraCalibration cam;
  cam.name = "front";
  cam.width_px = kW;
  cam.height_px = kH;
  cam.K << 100, 0, 99.5, 0, 100, 49.5, 0, 0, 1;
  Eigen::Matrix3d R;
  if (looking_up) {
    R << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // camera z = LiDAR +z: the sky
  } else {
    R << 0, -1, 0, 0, 0, -1, 1, 0, 0;  // camera z = LiDAR +x
  }
  cam.T_cam_lidar.linear() = R;
  return cam;
}

SensorBatch batch_with(const CameraCalibration& cam, cv::Mat image) {
  auto rig = std::make_shared<RigCalibration>();
  rig->cameras = {cam};
  SensorBatch batch;
  batch.stamp_ns = 500'000'000;
  batch.rig = rig;
  batch.images.push_back(CameraImage{0, 500'000'000, std::move(image)});
  return batch;
}

cv::Mat pattern_image(int w = kW, int h = kH) {
  cv::Mat bgr(h, w, CV_8UC3);
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) bgr.at<cv::Vec3b>(v, u) = cv::Vec3b(77, static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(u));
  }
  return bgr;
}

BatchRegistration walled_scene() {
  BatchRegistration r;
  auto add = [&](double x, double y, double z) {
    NewVoxel v;
    v.key = {static_cast<std::int32_t>(std::floor(x / 0.1)), static_cast<std::int32_t>(std::floor(y / 0.1)),
             static_cast<std::int32_t>(std::floor(z / 0.1))};
    v.x_m = static_cast<float>(x), v.y_m = static_cast<float>(y), v.z_m = static_cast<float>(z);
    v.stamp_ns = 500'000'000;
    r.voxels.push_back(v);
  };
  for (double y = -9.95; y < 10; y += 0.1) {
    for (double x = -4.95; x < 16; x += 0.1) add(x, y, -1.8);
  }
  for (double y = -0.95; y < 1.0; y += 0.1) {
    for (double z = -1.65; z < -0.8; z += 0.1) add(8.05, y, z);
  }
  r.T_world_lidar = Eigen::Isometry3d::Identity();
  return r;
}

Trajectory still_trajectory() {
  Trajectory t;
  for (std::int64_t ms = 0; ms <= 1000; ms += 100) t.append(ms * 1'000'000, Eigen::Isometry3d::Identity());
  return t;
}

TextureDatabase paint_all(std::vector<TextureJob> jobs) {
  TextureDatabase tdb;
  CpuTexturePainter painter(2);
  for (const TextureJob& job : jobs) painter.paint(job, tdb.get_or_create(job.key).texels);
  return tdb;
}

std::uint32_t texel_of(const TextureDatabase& tdb, double x, double y) {
  const TexelRef ref = texel_at(x, y);
  const NodeTexture* t = tdb.find(ref.node);
  return t == nullptr ? 0U : t->texels[ref.index()];
}

TEST(TerrainTextures, TexelsShowTheirProjectionAndGroundBehindAWallStaysUnmapped) {
  TerrainBuilder terrain;
  const TerrainBatchStats stats = terrain.add(batch_with(forward_camera(), pattern_image()), walled_scene(), still_trajectory());
  EXPECT_GT(stats.nonground, 120U);  // the wall (its lowest layers join the ground)
  EXPECT_GT(stats.texture_jobs, 0U);
  EXPECT_GT(stats.vertex_views_occluded, 0U);
  EXPECT_EQ(stats.views_seeing_nothing, 0U);
  const TextureDatabase tdb = paint_all(terrain.take_texture_jobs());
  std::size_t checked = 0, wrong = 0, hidden_painted = 0;
  for (double x = 5.01; x < 7.0; x += 0.1) {  // in front of the wall
    for (double y = -2.0; y < 2.0; y += 0.1) {
      const std::uint32_t t = texel_of(tdb, x, y);
      const double u = 99.5 - 100.0 * y / x, v = 49.5 + 180.0 / x;
      ++checked;
      wrong += texel_quality(t) == 0 || std::abs(texel_r(t) - std::floor(u + 0.5)) > 1 ||
               std::abs(texel_g(t) - std::floor(v + 0.5)) > 1 || texel_b(t) != 77;
    }
  }
  for (double x = 11.01; x < 13.0; x += 0.1) {  // behind it: hidden for |y| ≲ 1.4
    for (double y = -1.0; y < 1.0; y += 0.1) hidden_painted += texel_quality(texel_of(tdb, x, y)) > 0 ? 1U : 0U;
    for (double y = 3.0; y < 5.0; y += 0.1) {  // …and beside the wall's shadow: seen
      const std::uint32_t t = texel_of(tdb, x, y);
      const double u = 99.5 - 100.0 * y / x, v = 49.5 + 180.0 / x;
      ++checked;
      wrong += texel_quality(t) == 0 || std::abs(texel_r(t) - std::floor(u + 0.5)) > 1 ||
               std::abs(texel_g(t) - std::floor(v + 0.5)) > 1;
    }
  }
  EXPECT_GT(checked, 700U);
  EXPECT_EQ(wrong, 0U);
  EXPECT_EQ(hidden_painted, 0U);
  // Ground nearer than the image's bottom row (x < 180 / 50.5 ≈ 3.6 m) and behind the camera
  // is never seen.
  EXPECT_EQ(texel_quality(texel_of(tdb, 2.0, 0.0)), 0);
  EXPECT_EQ(texel_quality(texel_of(tdb, -3.0, 0.0)), 0);
}

TEST(TerrainTextures, AnImageOfTheWrongSizeOrACameraThatSeesNothingPaintsNothing) {
  {
    TerrainBuilder terrain;
    Diagnostics diagnostics;
    const TerrainBatchStats stats = terrain.add(batch_with(forward_camera(), pattern_image(kW / 2, kH)), walled_scene(),
                                                still_trajectory(), &diagnostics);
    EXPECT_EQ(stats.images_skipped, 1U);
    EXPECT_EQ(diagnostics.total(), 1U);
    EXPECT_EQ(stats.texture_jobs, 0U);
    EXPECT_TRUE(terrain.take_texture_jobs().empty());
    EXPECT_GT(stats.ground, 0U);  // the voxels still register
  }
  {
    TerrainBuilder terrain;
    const TerrainBatchStats stats =
        terrain.add(batch_with(forward_camera(true), pattern_image()), walled_scene(), still_trajectory());
    EXPECT_EQ(stats.images_used, 1U);
    EXPECT_EQ(stats.views_seeing_nothing, 1U);  // counted
    EXPECT_EQ(stats.texture_jobs, 0U);
    EXPECT_EQ(stats.vertices_painted, 0U);
    EXPECT_TRUE(terrain.take_texture_jobs().empty());
  }
}

}  // namespace
}  // namespace terrascope
