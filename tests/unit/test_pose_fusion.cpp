// The fusion of a drifting odometry with noisy, glitching GNSS fixes, against the exact truth the
// test drives: the odometry is the truth's own motion with a scale error and a heading drift
// added step by step, the fixes the truth's IMU position plus seeded noise, some of them jumped.

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/odometry/pose_fusion.hpp"

namespace terrascope::odometry {
namespace {

// A drive at 10 m/s with gentle curves (yaw rate up to 0.1 rad/s), sampled at 10 Hz.
std::vector<Eigen::Isometry3d> truth_drive(std::size_t sweeps) {
  std::vector<Eigen::Isometry3d> out;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, 1.8);
  for (std::size_t k = 0; k < sweeps; ++k) {
    out.push_back(T);
    const double t = 0.1 * static_cast<double>(k);
    Eigen::Isometry3d step = Eigen::Isometry3d::Identity();
    step.translation() = Eigen::Vector3d(1.0, 0, 0);
    step.linear() = Eigen::AngleAxisd(0.01 * std::sin(0.05 * t), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T = T * step;
  }
  return out;
}

struct FusionRun {
  double worst_first_half = 0.0;
  double worst_second_half = 0.0;
  FusionCounts counts;
};

// Runs the fusion over `truth` with a drifting odometry and fixes at 1 Hz (σ 2 m), `jumped`
// deciding which fixes are moved 6 m north. `extra` is called at each sweep to add bad input.
template <class Extra>
FusionRun run_fusion(const std::vector<Eigen::Isometry3d>& truth, const std::function<bool(std::size_t)>& jumped, Extra extra) {
  Eigen::Isometry3d T_imu_lidar = Eigen::Isometry3d::Identity();
  T_imu_lidar.translation() = Eigen::Vector3d(0.8, 0.0, 0.8);  // the LiDAR ahead of and above the IMU
  const Eigen::Isometry3d T_lidar_imu = T_imu_lidar.inverse();
  PoseFusion fusion(FusionConfig{}, T_imu_lidar, true);
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 2.0);
  Eigen::Isometry3d odom = truth.front();
  FusionRun out;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    if (k > 0) {
      // The odometry: each true step 1 % too long and turned 0.05 mrad to the left (0.29° per
      // 100 m: about KISS-ICP's class on KITTI, and worse in scale).
      Eigen::Isometry3d step = truth[k - 1].inverse() * truth[k];
      step.translation() *= 1.01;
      step.linear() = Eigen::AngleAxisd(0.00005, Eigen::Vector3d::UnitZ()).toRotationMatrix() * step.linear();
      odom = odom * step;
    }
    const std::int64_t t = static_cast<std::int64_t>(k) * 100'000'000;
    fusion.add_sweep(t, odom, std::nullopt);
    if (k % 10 == 0) {
      GnssFix fix;
      fix.stamp_ns = t;
      fix.position_m = (truth[k] * T_lidar_imu).translation() + Eigen::Vector3d(noise(rng), noise(rng), 0.0);
      if (jumped(k / 10)) fix.position_m.y() += 6.0;
      fix.sigma_h_m = 2.0;
      fusion.add_fix(fix);
    }
    extra(fusion, k, t);
    const double e = (fusion.pose().translation() - truth[k].translation()).head<2>().norm();
    double& worst = 2 * k < truth.size() ? out.worst_first_half : out.worst_second_half;
    worst = std::max(worst, e);
  }
  out.counts = fusion.counts();
  return out;
}

// Five minutes (3 km), the odometry drifting 1 % in scale and 0.05 mrad a sweep in heading (alone
// it ends about 250 m off), fixes of σ 2 m once a second of which one in 30 is jumped 6 m for
// 1–3 s: the fused position stays within 3 m all the way, the second half no worse than the first.
TEST(PoseFusion, HoldsADriftingOdometryToNoisyGlitchingFixes) {
  const auto truth = truth_drive(3000);
  // Jumps: fixes 30–31, 90–92, 150, 210–211, 270–272 (seconds).
  const auto jumped = [](std::size_t s) {
    return (s >= 30 && s <= 31) || (s >= 90 && s <= 92) || s == 150 || (s >= 210 && s <= 211) || (s >= 270 && s <= 272);
  };
  const FusionRun r = run_fusion(truth, jumped, [](PoseFusion&, std::size_t, std::int64_t) {});
  std::printf("worst horizontal error: first half %.2f m, second half %.2f m; fixes %zu, accepted %zu, rejected %zu\n",
              r.worst_first_half, r.worst_second_half, r.counts.fixes, r.counts.fixes_accepted, r.counts.fixes_rejected);
  EXPECT_LT(r.worst_first_half, 3.0);
  EXPECT_LT(r.worst_second_half, 3.0);
  EXPECT_LE(r.worst_second_half, r.worst_first_half + 0.5);
  EXPECT_EQ(r.counts.fixes, 300U);
  EXPECT_EQ(r.counts.resyncs, 0U);
}

// Bad fixes are refused and counted and the drive goes on: one 500 km away, one of NaNs, one older
// than the last, one at the same time as the last.
TEST(PoseFusion, RefusesFixesFarAwayNotFiniteOrOutOfOrder) {
  const auto truth = truth_drive(600);
  const auto none = [](std::size_t) { return false; };
  std::size_t added = 0;
  const FusionRun r = run_fusion(truth, none, [&](PoseFusion& f, std::size_t k, std::int64_t t) {
    GnssFix bad;
    bad.sigma_h_m = 2.0;
    if (k == 200) {
      bad.stamp_ns = t + 50'000'000;
      bad.position_m = Eigen::Vector3d(500'000.0, 0.0, 0.0);
    } else if (k == 250) {
      bad.stamp_ns = t + 50'000'000;
      bad.position_m = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
    } else if (k == 300) {
      bad.stamp_ns = t - 2'000'000'000;  // older than the fix before it
      bad.position_m = truth[k].translation();
    } else if (k == 350) {
      bad.stamp_ns = t;  // the same time as this sweep's fix
      bad.position_m = truth[k].translation();
    } else {
      return;
    }
    ++added;
    f.add_fix(bad);
  });
  EXPECT_EQ(added, 4U);
  EXPECT_EQ(r.counts.fixes, 60U + 4U);
  EXPECT_EQ(r.counts.fixes_rejected, 4U);
  EXPECT_LT(r.worst_second_half, 3.0);
}

// A fix stamped an hour ahead (a forged or broken clock) is refused; it neither holds the later
// genuine fixes behind it nor makes them "not newer": all 60 are taken.
TEST(PoseFusion, AFixFarInTheFutureDoesNotStopTheGenuineOnes) {
  const auto truth = truth_drive(600);
  const auto none = [](std::size_t) { return false; };
  const FusionRun r = run_fusion(truth, none, [&](PoseFusion& f, std::size_t k, std::int64_t t) {
    if (k != 100) return;
    GnssFix future;
    future.stamp_ns = t + 3'600'000'000'000;
    future.position_m = truth[k].translation();
    future.sigma_h_m = 2.0;
    f.add_fix(future);
  });
  EXPECT_EQ(r.counts.fixes, 61U);
  EXPECT_EQ(r.counts.fixes_rejected, 1U);
  EXPECT_EQ(r.counts.fixes_accepted, 60U);
  EXPECT_LT(r.worst_second_half, 3.0);
}

// A permanent offset (the fixes move 30 m east and stay there, as after a datum change): the
// first five are glitches, then the fusion resyncs and follows them.
TEST(PoseFusion, APermanentOffsetIsAResyncNotAnEndlessGlitch) {
  const auto truth = truth_drive(1200);
  Eigen::Isometry3d T_imu_lidar = Eigen::Isometry3d::Identity();
  PoseFusion fusion(FusionConfig{}, T_imu_lidar, true);
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const std::int64_t t = static_cast<std::int64_t>(k) * 100'000'000;
    fusion.add_sweep(t, truth[k], std::nullopt);
    if (k % 10 == 0) {
      GnssFix fix;
      fix.stamp_ns = t;
      fix.position_m = truth[k].translation() + (k >= 600 ? Eigen::Vector3d(30.0, 0.0, 0.0) : Eigen::Vector3d::Zero());
      fix.sigma_h_m = 1.0;
      fusion.add_fix(fix);
    }
  }
  EXPECT_EQ(fusion.counts().resyncs, 1U);
  EXPECT_EQ(fusion.counts().fixes_rejected, 4U);
  const Eigen::Vector3d offset = fusion.pose().translation() - truth.back().translation();
  EXPECT_NEAR(offset.x(), 30.0, 1.5);
  EXPECT_NEAR(offset.y(), 0.0, 1.5);
}

}  // namespace
}  // namespace terrascope::odometry
