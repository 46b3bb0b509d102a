// Eq. 1's extrinsics and per-firing poses on the built-in synthetic drive, whose scene is an
// exact ground truth: on a turn, a wrong lever arm, an un-inverted calibration or one pose
// per sweep put registered voxels off the surfaces.

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "core/terrain/registration.hpp"
#include "tests/support/synthetic_drive.hpp"

namespace terrascope {
namespace {

struct Residuals {
  double median_m = 0.0;
  double p95_m = 0.0;
  std::size_t count = 0;
};

enum class Mount { kCorrect, kInverted, kNoLeverArm };

// Registers sweeps [first, last) of a noise-free drive and measures how far each new voxel's
// first point is from the true surface.
Residuals register_and_measure(std::size_t first, std::size_t last, Mount mount, bool per_firing_poses) {
  SyntheticDriveConfig cfg;
  cfg.range_noise_m = 0.0;
  cfg.duration_s = static_cast<double>(last) / 10.0;
  SyntheticDrive drive(cfg);
  auto rig = std::make_shared<RigCalibration>(*drive.rig());
  if (mount == Mount::kInverted) rig->T_imu_lidar = rig->T_imu_lidar.inverse();
  if (mount == Mount::kNoLeverArm) rig->T_imu_lidar.translation().setZero();

  Registration reg(RegistrationConfig{.anchor = cfg.anchor});  // the scene's own origin
  std::vector<double> residuals;
  for (std::size_t i = first; i < last; ++i) {
    SensorBatch b = drive.read(i);
    b.rig = rig;
    if (!per_firing_poses) b.lidar.firings = {{b.stamp_ns, 0, static_cast<std::uint32_t>(b.lidar.points.size())}};
    const BatchRegistration r = reg.process(b);
    EXPECT_EQ(r.points_without_pose, 0u);
    for (const NewVoxel& v : r.voxels) {
      residuals.push_back(drive.scene().distance_to_surface(Eigen::Vector3f(v.x_m, v.y_m, v.z_m).cast<double>()));
    }
  }
  std::sort(residuals.begin(), residuals.end());
  Residuals out;
  out.count = residuals.size();
  if (!residuals.empty()) {
    out.median_m = residuals[residuals.size() / 2];
    out.p95_m = residuals[residuals.size() * 95 / 100];
  }
  return out;
}

// The first 180° turn starts 40 m into the loop (10.3 s at 3.87 m/s): sweeps 105–125 are on it.
constexpr std::size_t kTurnFirst = 105;
constexpr std::size_t kTurnLast = 125;

TEST(SyntheticDrive, CorrectExtrinsicsPutVoxelsOnTheSurfacesWhileTurning) {
  const Residuals r = register_and_measure(kTurnFirst, kTurnLast, Mount::kCorrect, true);
  ASSERT_GT(r.count, 100'000u);
  // Exact geometry: only float rounding of positions remains.
  EXPECT_LT(r.median_m, 1e-4);
  EXPECT_LT(r.p95_m, 1e-3);
}

TEST(SyntheticDrive, UninvertedCalibrationShowsOnATurn) {
  const Residuals r = register_and_measure(kTurnFirst, kTurnLast, Mount::kInverted, true);
  EXPECT_GT(r.median_m, 0.05);
}

TEST(SyntheticDrive, MissingLeverArmShowsOnATurn) {
  const Residuals r = register_and_measure(kTurnFirst, kTurnLast, Mount::kNoLeverArm, true);
  EXPECT_GT(r.median_m, 0.05);
}

TEST(SyntheticDrive, OnePosePerSweepSmearsATurningSweep) {
  const Residuals deskewed = register_and_measure(kTurnFirst, kTurnLast, Mount::kCorrect, true);
  const Residuals smeared = register_and_measure(kTurnFirst, kTurnLast, Mount::kCorrect, false);
  // Yaw rate 3.87/12 = 0.32 rad/s: up to 1.8° of rotation within a sweep.
  EXPECT_GT(smeared.median_m, 0.01);
  EXPECT_GT(smeared.median_m, 50 * deskewed.median_m);
}

TEST(SyntheticDrive, NavigationRoundTripsThroughGeodeticToTheTruePose) {
  SyntheticDrive drive(SyntheticDriveConfig{.duration_s = 3.0});
  Registration reg(RegistrationConfig{.anchor = drive.config().anchor});
  for (std::size_t i = 0; i < drive.size(); ++i) reg.process(drive.read(i));
  for (const std::int64_t t : {drive.stamp_ns(5), drive.stamp_ns(20) + 33'000'000}) {
    const auto T = reg.trajectory().pose_at(t);
    ASSERT_TRUE(T);
    const Eigen::Isometry3d truth = drive.T_world_imu(t);
    // 100 Hz samples on a 12 m-radius turn at most: linear interpolation error < 1 mm.
    EXPECT_LT((T->translation() - truth.translation()).norm(), 1e-3);
    EXPECT_LT(Eigen::AngleAxisd(T->linear().transpose() * truth.linear()).angle(), 1e-4);
  }
}

TEST(SyntheticDrive, IsDeterministicAndHasHdl32eSweeps) {
  SyntheticDrive a(SyntheticDriveConfig{.duration_s = 1.0, .seed = 7});
  SyntheticDrive b(SyntheticDriveConfig{.duration_s = 1.0, .seed = 7});
  const SensorBatch x = a.read(3);
  const SensorBatch y = b.read(3);
  ASSERT_EQ(x.lidar.points.size(), y.lidar.points.size());
  EXPECT_EQ(x.lidar.points[1000].x_m, y.lidar.points[1000].x_m);
  EXPECT_EQ(a.size(), 10u);
  // 0.1 s / 46.08 µs = 2170 firings of at most 32 returns.
  EXPECT_LE(x.lidar.firings.size(), 2170u);
  EXPECT_GT(x.lidar.firings.size(), 2100u);
  EXPECT_LE(x.lidar.points.size(), 2170u * 32);
  EXPECT_EQ(x.lidar.firings.front().stamp_ns, x.stamp_ns);
}

}  // namespace
}  // namespace terrascope
