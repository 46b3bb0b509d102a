// The simulated world, LiDAR and cameras against analytic ground truth.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/sensors/lidar_model.hpp"
#include "core/base/process_memory.hpp"
#include "sim/sim_camera.hpp"
#include "sim/sim_lidar.hpp"
#include "sim/sim_rig.hpp"
#include "sim/world.hpp"

namespace terrascope::sim {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

const World& flat_world() {
  static const World w(WorldConfig{.terrain_amplitude = 0.0, .objects = false});
  return w;
}

const World& default_world() {
  static const World w(WorldConfig{});
  return w;
}

TEST(SimLidar, FlatGroundReturnsLieAtTheAnalyticRanges) {
  // A level LiDAR 1.9 m above flat ground: a laser at elevation ω < 0 meets the ground at
  // range h / sin(−ω), whatever the azimuth; lasers at ω ≥ 0 see only sky.
  const double h = 1.9;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(3.0, -7.0, h);
  for (const int az_cdeg : {0, 4500, 12345, 27000, 35999}) {
    const auto az = static_cast<std::uint16_t>(az_cdeg);
    const SimFiring f = fire(flat_world(), T, az, 0);
    for (std::size_t l = 0; l < hdl32e::kLasers; ++l) {
      const double el = hdl32e::kVerticalAnglesDeg[l];
      if (el >= 0.0) {
        EXPECT_EQ(f.distance_2mm[l], 0) << "laser " << l;
        continue;
      }
      const double expected = h / std::sin(-el * kDeg);
      if (expected > hdl32e::kMaxRange_m) {
        EXPECT_EQ(f.distance_2mm[l], 0);
        continue;
      }
      // 2 mm distance units: within half a unit, plus float ray casting.
      EXPECT_NEAR(f.distance_2mm[l] * 0.002, expected, 0.0012) << "laser " << l << " az " << az;
      EXPECT_TRUE(is_ground(Material::kAsphalt));
      EXPECT_NEAR(f.true_point_m[l].z(), 0.0, 1e-4);
    }
  }
}

TEST(SimLidar, LaserDirectionConvention) {
  // Azimuth is clockwise seen from above: 90° points to the right (−y).
  const Eigen::Vector3d right = laser_direction(90.0, 0.0);
  EXPECT_NEAR(right.x(), 0.0, 1e-12);
  EXPECT_NEAR(right.y(), -1.0, 1e-12);
  const Eigen::Vector3d down = laser_direction(0.0, -30.67);
  EXPECT_NEAR(down.z(), -std::sin(30.67 * kDeg), 1e-12);
}

TEST(SimCamera, ProjectingTheRayCastersHitLandsOnItsPixel) {
  const World& world = default_world();
  const RigCalibration rig = make_sim_rig();
  Eigen::Isometry3d T_world_lidar = Eigen::Isometry3d::Identity();
  T_world_lidar.linear() = Eigen::AngleAxisd(1.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T_world_lidar.translation() = Eigen::Vector3d(0.0, -60.0, world.ground_height_m(0.0, -60.0) + 1.9);
  for (const CameraCalibration& cam : rig.cameras) {
    const cv::Mat image = render_camera(world, cam, T_world_lidar, 2);
    const Eigen::Isometry3d T_world_cam = T_world_lidar * cam.T_cam_lidar.inverse();
    int hits = 0;
    for (const auto& [u, v] : {std::pair{100, 400}, std::pair{329, 246}, std::pair{600, 300}, std::pair{20, 480}}) {
      const Eigen::Vector3d dir = T_world_cam.linear() * (cam.K.inverse() * Eigen::Vector3d(u, v, 1.0));
      const auto hit = world.cast(T_world_cam.translation(), dir, 0.05, 500.0);
      if (!hit) continue;
      ++hits;
      // The hit, taken back into the LiDAR frame and projected, is the pixel it came from.
      const auto px = cam.project(T_world_lidar.inverse() * hit->point_m);
      ASSERT_TRUE(px) << cam.name;
      EXPECT_NEAR(px->x(), u, 1e-3) << cam.name;
      EXPECT_NEAR(px->y(), v, 1e-3) << cam.name;
      // And the image shows that surface's colour there.
      const cv::Vec3b expected = encode_pixel(world.shaded_color(*hit));
      EXPECT_EQ(image.at<cv::Vec3b>(v, u), expected) << cam.name << " at " << u << "," << v;
    }
    EXPECT_GE(hits, 2) << cam.name;  // the lower pixels look at the ground
  }
}

TEST(SimCamera, GroundPixelsShowTheTrueGroundColour) {
  // Looking down at the road and the verge: wherever a pixel's ray meets the ground at (x, y),
  // the image holds ground_color(x, y) — the truth later texture tests compare against.
  const World& world = default_world();
  const RigCalibration rig = make_sim_rig();
  Eigen::Isometry3d T_world_lidar = Eigen::Isometry3d::Identity();
  T_world_lidar.translation() = Eigen::Vector3d(20.0, -1.5, world.ground_height_m(20.0, -1.5) + 1.9);
  const CameraCalibration& cam = rig.cameras[0];
  const cv::Mat image = render_camera(world, cam, T_world_lidar, 2);
  const Eigen::Isometry3d T_world_cam = T_world_lidar * cam.T_cam_lidar.inverse();
  int ground = 0;
  for (int v = 300; v < cam.height_px; v += 37) {
    for (int u = 0; u < cam.width_px; u += 53) {
      const Eigen::Vector3d dir = T_world_cam.linear() * (cam.K.inverse() * Eigen::Vector3d(u, v, 1.0));
      const auto hit = world.cast(T_world_cam.translation(), dir, 0.05, 500.0);
      if (!hit || !is_ground(hit->material)) continue;
      ++ground;
      EXPECT_EQ(image.at<cv::Vec3b>(v, u), encode_pixel(world.ground_color(hit->point_m.x(), hit->point_m.y())))
          << u << "," << v;
    }
  }
  EXPECT_GT(ground, 20);
}

TEST(SimWorld, TerrainSlopesStayUnder15Degrees) {
  const WorldConfig c;
  double max_slope = 0.0;
  for (double x = -160; x <= 160; x += 2.5) {
    for (double y = -160; y <= 160; y += 2.5) {
      max_slope = std::max(max_slope, std::acos(terrain_normal(c, x, y).z()) / kDeg);
    }
  }
  EXPECT_LE(max_slope, 15.0);
  EXPECT_GE(max_slope, 8.0);  // and it is rolling, not flat
}

TEST(SimWorld, HasTheIssuesIngredientsOnAtLeast300By300Metres) {
  const WorldLayout& w = default_world().layout();
  EXPECT_GE(2 * w.config.half_size_m, 300.0);
  EXPECT_GE(w.road_offsets_m.size(), 3u);
  EXPECT_GT(w.buildings.size(), 20u);
  EXPECT_GT(std::count_if(w.buildings.begin(), w.buildings.end(), [](const Building& b) { return b.overhang_m > 0; }), 5);
  EXPECT_GT(w.trees.size(), 50u);
  EXPECT_GT(w.cars.size(), 5u);
  EXPECT_GT(w.poles.size(), 10u);
  // Road centre, lane marking, grass and gravel are all on the ground somewhere.
  // The road along y = 0: a centre dash where x mod 9 < 3, the gap after it, a lane, the edge line.
  EXPECT_EQ(ground_material(w, 10.5, 0.0), Material::kLaneMarking);
  EXPECT_EQ(ground_material(w, 14.5, 0.0), Material::kAsphalt);
  EXPECT_EQ(ground_material(w, 14.5, 1.7), Material::kAsphalt);
  EXPECT_EQ(ground_material(w, 14.5, 3.2), Material::kLaneMarking);
  EXPECT_EQ(ground_material(w, 1.0, 0.0), Material::kAsphalt);  // inside the crossing with x = 0
  EXPECT_EQ(ground_material(w, 50.0, 50.0), Material::kGravel);   // the park track
  int grass = 0;
  for (double x = -150; x < 150; x += 7) grass += ground_material(w, x, 37.0) == Material::kGrass;
  EXPECT_GT(grass, 5);
}

TEST(SimWorld, SameSeedSameWorldOtherSeedOtherWorld) {
  const World a(WorldConfig{.seed = 5});
  const World b(WorldConfig{.seed = 5});
  const World c(WorldConfig{.seed = 6});
  ASSERT_EQ(a.layout().buildings.size(), b.layout().buildings.size());
  EXPECT_EQ(a.layout().buildings[3].min_m, b.layout().buildings[3].min_m);
  EXPECT_EQ(a.triangle_count(), b.triangle_count());
  EXPECT_NE(a.triangle_count(), c.triangle_count());
}

}  // namespace
}  // namespace terrascope::sim

namespace terrascope::sim {
namespace {

// Embree's memory monitor counts what a world's BVH holds (Embree maps it itself, so malloc's
// statistics miss it) and gives it back when the world goes.
TEST(SimWorld, EmbreeMemoryIsCountedWhileAWorldExistsAndReturnedAfter) {
  const std::size_t before = embree_bytes_in_use();
  std::size_t during = 0;
  {
    const World w(WorldConfig{});
    during = embree_bytes_in_use();
  }
  const std::size_t after = embree_bytes_in_use();
  std::printf("Embree: %.1f MB for the default world\n", static_cast<double>(during - before) / 1e6);
  EXPECT_GT(during, before + 1'000'000);  // a world of buildings, trees and cars: megabytes
  EXPECT_LT(after, before + (during - before) / 10);
}

}  // namespace
}  // namespace terrascope::sim
