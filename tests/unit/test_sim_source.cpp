// The simulated robot end to end: packets through the shared Velodyne decoder, ground truth,
// determinism, navigation noise and glitches, drive commands.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <memory>

#include "core/geometry/pose.hpp"
#include "sim/sim_source.hpp"

namespace terrascope::sim {
namespace {

std::shared_ptr<const World> shared_world() {
  static const auto w = std::make_shared<const World>(WorldConfig{});
  return w;
}

SimConfig quick_config() {
  SimConfig c;
  c.duration_s = 3.0;
  c.render_cameras = false;
  return c;
}

TEST(SimSource, DecodedPointsAreTheTrueHitsSeenFromTheTruePose) {
  SimSource sim(quick_config(), shared_world());
  const SensorBatch b = sim.read(4);
  const SimTruth& truth = sim.truth();
  ASSERT_GT(b.lidar.points.size(), 30'000u);
  ASSERT_EQ(truth.labels.size(), b.lidar.points.size());
  // About one rotation of 2170 firings at 10 Hz, each firing with its own time.
  EXPECT_NEAR(static_cast<double>(b.lidar.firings.size()), 2170.0, 40.0);
  for (std::size_t f = 1; f < b.lidar.firings.size(); ++f) {
    EXPECT_GT(b.lidar.firings[f].stamp_ns, b.lidar.firings[f - 1].stamp_ns);
  }
  double worst = 0.0;
  for (const FiringSpan& f : b.lidar.firings) {
    const Eigen::Isometry3d T = sim.vehicle().T_world_imu(f.stamp_ns) * b.rig->T_imu_lidar;
    for (std::uint32_t p = f.begin; p < f.end; ++p) {
      const LidarPoint& q = b.lidar.points[p];
      const Eigen::Vector3d world = T * Eigen::Vector3f(q.x_m, q.y_m, q.z_m).cast<double>();
      worst = std::max(worst, (world - truth.points_m[p].cast<double>()).norm());
    }
  }
  // The rays are cast at the encoded azimuth, so only the 2 mm range unit (±1 mm) and float
  // rounding remain.
  EXPECT_LT(worst, 0.0012);
}

TEST(SimSource, LabelsSeparateGroundFromObjects) {
  SimSource sim(quick_config(), shared_world());
  sim.read(0);
  std::size_t ground = 0;
  std::size_t other = 0;
  for (std::size_t i = 0; i < sim.truth().labels.size(); ++i) {
    const std::uint16_t l = sim.truth().labels[i];
    const Eigen::Vector3f& p = sim.truth().points_m[i];
    if (l == label::kRoad || l == label::kLaneMarking || l == label::kTerrain || l == label::kOtherGround) {
      ++ground;
      EXPECT_NEAR(p.z(), sim.world().ground_height_m(p.x(), p.y()), 0.01);  // the mesh samples it every 1 m
    } else {
      ++other;
    }
  }
  EXPECT_GT(ground, other / 4);
  EXPECT_GT(other, 1000u);
}

TEST(SimSource, SameSeedGivesByteIdenticalPacketsAndImages) {
  SimConfig c = quick_config();
  c.render_cameras = true;
  c.camera_rate_hz = 10.0;
  SimSource a(c, shared_world());
  SimSource b(c, shared_world());
  for (std::size_t i = 0; i < 2; ++i) {
    const SensorBatch x = a.read(i);
    const SensorBatch y = b.read(i);
    ASSERT_EQ(a.packets().size(), b.packets().size());
    for (std::size_t p = 0; p < a.packets().size(); ++p) {
      ASSERT_EQ(std::memcmp(a.packets()[p].payload.data(), b.packets()[p].payload.data(), a.packets()[p].payload.size()), 0);
    }
    ASSERT_GE(x.images.size(), 3u);  // one set of three at 10 Hz, two when a frame time falls on the edge
    ASSERT_EQ(x.images.size(), y.images.size());
    for (std::size_t k = 0; k < x.images.size(); ++k) {
      const cv::Mat& m = x.images[k].bgr;
      ASSERT_EQ(m.total() * m.elemSize(), y.images[k].bgr.total() * y.images[k].bgr.elemSize());
      EXPECT_EQ(std::memcmp(m.data, y.images[k].bgr.data, m.total() * m.elemSize()), 0);
    }
    ASSERT_EQ(x.nav.size(), y.nav.size());
    EXPECT_EQ(x.nav.back().lat_deg, y.nav.back().lat_deg);
  }
}

TEST(SimSource, NavigationAt100HzWithTheConfiguredNoise) {
  SimConfig c = quick_config();
  c.nav.position_sigma_m = 0.05;
  SimSource sim(c, shared_world());
  const SensorBatch b = sim.read(10);
  ASSERT_GE(b.nav.size(), 10u);
  for (std::size_t k = 1; k < b.nav.size(); ++k) EXPECT_EQ(b.nav[k].stamp_ns - b.nav[k - 1].stamp_ns, 10'000'000);
  double sum_sq = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < 30; ++i) {
    const SensorBatch bi = sim.read(11 + i);
    for (const NavSample& s : bi.nav) {
      const Eigen::Vector3d p = sim.world_frame().to_enu({s.lat_deg, s.lon_deg, s.alt_m});
      const Eigen::Vector3d t = sim.vehicle().T_world_imu(s.stamp_ns).translation();
      sum_sq += (p - t).head<2>().squaredNorm();
      n += 2;
    }
  }
  EXPECT_NEAR(std::sqrt(sum_sq / n), 0.05, 0.01);  // per-axis σ
}

TEST(SimSource, GlitchesJumpAndDropAsConfigured) {
  SimConfig c = quick_config();
  c.duration_s = 60.0;
  c.nav.position_sigma_m = 0.0;
  c.nav.altitude_sigma_m = 0.0;
  c.nav.attitude_sigma_rad = 0.0;
  c.nav.jumps_per_min = 6.0;
  c.nav.dropouts_per_min = 6.0;
  const LocalTangentPlane frame(c.anchor);
  const NavSimulator nav(c.nav, frame, c.start_stamp_ns);
  const auto glitches = nav.glitches_between(c.start_stamp_ns, c.start_stamp_ns + 60'000'000'000);
  ASSERT_GE(glitches.size(), 3u);  // 12 expected per minute
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (const NavGlitch& g : glitches) {
    const std::int64_t k = nav.sample_index_at_or_after(g.begin_ns);
    if (nav.sample_time_ns(k) >= g.end_ns) continue;
    const auto s = nav.measure(k, T);
    if (g.kind == NavGlitchKind::kDropout) {
      EXPECT_FALSE(s);
    } else if (g.kind == NavGlitchKind::kJump && s) {
      EXPECT_GE(frame.to_enu({s->lat_deg, s->lon_deg, s->alt_m}).norm(), c.nav.jump_m - 1e-6);
    }
  }
}

TEST(Vehicle, DriveCommandsRespectTheAccelerationLimit) {
  SimSource sim(quick_config(), shared_world());
  Vehicle& v = sim.vehicle();
  const std::int64_t t0 = v.now_ns();
  v.command({2.0, 0.0});
  v.advance_to(t0 + 500'000'000);
  EXPECT_NEAR(v.speed_mps(), 3.87 - 1.5 * 0.5, 1e-9);  // decelerating at 1.5 m/s² for 0.5 s
  v.advance_to(t0 + 2'000'000'000);
  EXPECT_NEAR(v.speed_mps(), 2.0, 1e-9);
  const Eigen::Vector3d a = v.T_world_imu(t0 + 2'000'000'000).translation();
  v.advance_to(t0 + 3'000'000'000);
  const Eigen::Vector3d b = v.T_world_imu(t0 + 3'000'000'000).translation();
  EXPECT_NEAR((b - a).head<2>().norm(), 2.0, 1e-6);  // straight ahead at 2 m/s
  v.stop();
  v.advance_to(t0 + 5'000'000'000);
  EXPECT_EQ(v.speed_mps(), 0.0);
}

}  // namespace
}  // namespace terrascope::sim
