// Eq. 1 and the OXTS attitude convention against transforms worked out by hand.

#include <cmath>
#include <numbers>
#include <vector>

#include <Eigen/QR>
#include <gtest/gtest.h>

#include "core/terrain/flag_map.hpp"
#include "core/geometry/pose.hpp"

namespace terrascope {
namespace {

constexpr double kPi = std::numbers::pi;

void expect_near(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double tol = 1e-9) {
  EXPECT_NEAR(a.x(), b.x(), tol);
  EXPECT_NEAR(a.y(), b.y(), tol);
  EXPECT_NEAR(a.z(), b.z(), tol);
}

TEST(Pose, OxtsAttitudeConvention) {
  // yaw 0 = east, counter-clockwise positive: yaw 90° points the IMU's x axis north.
  expect_near(attitude_from_oxts(0, 0, kPi / 2) * Eigen::Vector3d::UnitX(), {0, 1, 0});
  // pitch positive = front down.
  EXPECT_LT((attitude_from_oxts(0, 0.1, 0) * Eigen::Vector3d::UnitX()).z(), 0.0);
  // roll positive = left side up.
  EXPECT_GT((attitude_from_oxts(0.1, 0, 0) * Eigen::Vector3d::UnitY()).z(), 0.0);
  // R = Rz(yaw)·Ry(pitch)·Rx(roll): roll 90° then yaw 90° sends y (left) to up.
  expect_near(attitude_from_oxts(kPi / 2, 0, kPi / 2) * Eigen::Vector3d::UnitY(), {0, 0, 1});
  const Eigen::Vector3d rpy(0.03, -0.2, 2.5);
  expect_near(oxts_from_attitude(attitude_from_oxts(rpy.x(), rpy.y(), rpy.z())), rpy, 1e-12);
}

TEST(Pose, Eq1LeverArmHandComputed) {
  // p' = R(p + L_c) + L − L_0 with R = yaw 90°, L_c = (1, 0, 0.5), L = (10, 20, 1),
  // L_0 = (8, 20, 0), p = (2, 0, 0): p + L_c = (3, 0, 0.5), R·(…) = (0, 3, 0.5),
  // + L − L_0 = (2, 3, 1.5).
  Eigen::Isometry3d T_world_imu = Eigen::Isometry3d::Identity();
  T_world_imu.linear() = attitude_from_oxts(0, 0, kPi / 2);
  T_world_imu.translation() = Eigen::Vector3d(10, 20, 1);
  Eigen::Isometry3d T_imu_lidar = Eigen::Isometry3d::Identity();
  T_imu_lidar.translation() = Eigen::Vector3d(1, 0, 0.5);
  const Eigen::Vector3d L0(8, 20, 0);
  expect_near(T_world_imu * T_imu_lidar * Eigen::Vector3d(2, 0, 0) - L0, {2, 3, 1.5});

  // Through the flag map: centre L_0 = key (80, 200, 0) at μ = 0.1; world (10, 23, 1.5)
  // → key (100, 230, 15).
  FlagMap map(FlagMapConfig{}, VoxelKey{80, 200, 0});
  std::vector<NewVoxel> out;
  map.insert(std::vector<LidarPoint>{{2.0F, 0.0F, 0.0F, 0.0F}}, T_world_imu * T_imu_lidar, 0, out);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0].key, (VoxelKey{100, 230, 15}));
}

TEST(Pose, Eq1FullExtrinsicHandComputed) {
  // The LiDAR is yawed 90° on the IMU and 1 m ahead; the vehicle faces north (yaw 90°) at
  // (5, 5, 0). A LiDAR-frame point (1, 0, 0) is (0, 1, 0) + (1, 0, 0) = (1, 1, 0) in the IMU
  // frame and R_z(90°)·(1, 1, 0) + (5, 5, 0) = (4, 6, 0) in the world.
  Eigen::Isometry3d T_imu_lidar = Eigen::Isometry3d::Identity();
  T_imu_lidar.linear() = attitude_from_oxts(0, 0, kPi / 2);
  T_imu_lidar.translation() = Eigen::Vector3d(1, 0, 0);
  Eigen::Isometry3d T_world_imu = Eigen::Isometry3d::Identity();
  T_world_imu.linear() = attitude_from_oxts(0, 0, kPi / 2);
  T_world_imu.translation() = Eigen::Vector3d(5, 5, 0);
  expect_near(T_world_imu * T_imu_lidar * Eigen::Vector3d(1, 0, 0), {4, 6, 0});
}

TEST(Trajectory, InterpolatesPositionLinearlyAndAttitudeBySlerp) {
  Trajectory traj(TrajectoryConfig{.max_interpolation_gap_ns = 2'000'000'000});
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
  b.linear() = attitude_from_oxts(0, 0, kPi / 2);
  b.translation() = Eigen::Vector3d(10, 0, 2);
  ASSERT_TRUE(traj.append(1'000'000'000, a));
  ASSERT_TRUE(traj.append(2'000'000'000, b));
  const auto mid = traj.pose_at(1'500'000'000);
  ASSERT_TRUE(mid);
  expect_near(mid->translation(), {5, 0, 1});
  EXPECT_NEAR(oxts_from_attitude(mid->linear()).z(), kPi / 4, 1e-12);
  const auto quarter = traj.pose_at(1'250'000'000);
  EXPECT_NEAR(oxts_from_attitude(quarter->linear()).z(), kPi / 8, 1e-12);
  // Exactly on a sample.
  expect_near(traj.pose_at(2'000'000'000)->translation(), {10, 0, 2});
}

TEST(Trajectory, ExtrapolatesOnlyWithinTheLimit) {
  Trajectory traj(TrajectoryConfig{.max_extrapolation_ns = 100'000'000, .max_interpolation_gap_ns = 2'000'000'000});
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
  b.translation() = Eigen::Vector3d(1, 0, 0);  // 1 m/s east
  traj.append(0, a);
  traj.append(1'000'000'000, b);
  const auto before = traj.pose_at(-50'000'000);
  ASSERT_TRUE(before);
  EXPECT_NEAR(before->translation().x(), -0.05, 1e-12);
  EXPECT_NEAR(traj.pose_at(1'080'000'000)->translation().x(), 1.08, 1e-12);
  EXPECT_FALSE(traj.pose_at(-150'000'000));
  EXPECT_FALSE(traj.pose_at(1'200'000'000));
}

TEST(Trajectory, DoesNotInterpolateAcrossADropout) {
  Trajectory traj;  // default: no interpolation across more than 0.3 s
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  traj.append(0, p);
  p.translation().x() = 0.1;
  traj.append(100'000'000, p);
  p.translation().x() = 1.0;
  traj.append(1'000'000'000, p);  // 0.9 s later: a dropout
  ASSERT_TRUE(traj.pose_at(50'000'000));
  EXPECT_NEAR(traj.pose_at(50'000'000)->translation().x(), 0.05, 1e-12);
  EXPECT_FALSE(traj.pose_at(500'000'000));
  EXPECT_FALSE(traj.pose_at(999'999'999));
  ASSERT_TRUE(traj.pose_at(1'000'000'000));  // on a sample, and extrapolation beyond it, still work
  EXPECT_TRUE(traj.pose_at(1'100'000'000));
  EXPECT_TRUE(traj.pose_at(100'000'000));
}

TEST(Trajectory, SmoothsA100HzTracksNoiseButNotSteadyMotionOrA10HzTrack) {
  auto at = [](double t) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(3.87 * t, 1.0 - 0.5 * t, 40.0 + 0.1 * t);  // steady motion
    return T;
  };
  // 100 Hz with ±2 cm of alternating noise (the worst case for a polynomial fit: it averages to
  // a fraction of ±2 cm in the middle, more at the newest end where the window is one-sided).
  Trajectory noisy;
  Trajectory clean;
  for (int i = 0; i <= 200; ++i) {
    const double t = i * 0.01;
    Eigen::Isometry3d T = at(t);
    T.translation() += Eigen::Vector3d::Constant(i % 2 == 0 ? 0.02 : -0.02);
    noisy.append(static_cast<std::int64_t>(i) * 10'000'000, T);
    clean.append(static_cast<std::int64_t>(i) * 10'000'000, at(t));
  }
  for (const double t : {0.5, 1.0, 1.5}) {
    const auto stamp = static_cast<std::int64_t>(std::llround(t * 1e9));
    EXPECT_LT((noisy.pose_at(stamp)->translation() - at(t).translation()).norm(), 0.004) << t;  // raw: 0.035
    EXPECT_LT((clean.pose_at(stamp)->translation() - at(t).translation()).norm(), 1e-9) << t;  // unbiased
  }
  EXPECT_LT((clean.pose_at(2'000'000'000)->translation() - at(2.0).translation()).norm(), 1e-9);  // newest end
  EXPECT_LT((noisy.pose_at(2'000'000'000)->translation() - at(2.0).translation()).norm(), 0.02);
  // 10 Hz (KITTI's OXTS, already a filtered solution): 11 samples in a window, left as they are.
  Trajectory slow;
  for (int i = 0; i <= 20; ++i) {
    Eigen::Isometry3d T = at(i * 0.1);
    T.translation().z() += i % 2 == 0 ? 0.02 : -0.02;
    slow.append(static_cast<std::int64_t>(i) * 100'000'000, T);
  }
  EXPECT_NEAR(slow.pose_at(1'000'000'000)->translation().z(), at(1.0).translation().z() + 0.02, 1e-12);
}

TEST(Trajectory, FollowsACornerWithoutCuttingItAndSmoothsTiltByDefault) {
  // A corner of radius 8 m at 3.87 m/s (1.87 m/s² sideways, 0.48 rad/s of yaw), sampled at
  // 100 Hz. A linear fit over ±0.5 s would cut the corner by a·w²/6 ≈ 7.8 cm; the quadratic
  // follows it. Attitude smoothing follows a steady turn without lag; by default it smooths
  // the tilt (here the roll noise) and leaves the heading as measured.
  const double r = 8.0, v = 3.87, omega = v / r;
  auto at = [&](double t) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(r * std::sin(omega * t), r - r * std::cos(omega * t), 40.0);
    T.linear() = Eigen::AngleAxisd(omega * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    return T;
  };
  // ±0.03° of alternating roll and yaw noise on every other sample.
  const double noise = 0.0005;
  TrajectoryConfig full, off;
  full.attitude_smoothing = AttitudeSmoothing::kFull;
  off.attitude_smoothing = AttitudeSmoothing::kOff;
  Trajectory clean, noisy, noisy_raw(off), noisy_full(full), clean_full(full);
  for (int i = 0; i <= 300; ++i) {
    const double t = i * 0.01;
    const double e = i % 2 == 0 ? noise : -noise;
    Eigen::Isometry3d T = at(t);
    T.linear() = T.linear() * Eigen::AngleAxisd(e, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                 Eigen::AngleAxisd(e, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const auto stamp = static_cast<std::int64_t>(i) * 10'000'000;
    for (Trajectory* traj : {&noisy, &noisy_raw, &noisy_full}) traj->append(stamp, T);
    for (Trajectory* traj : {&clean, &clean_full}) traj->append(stamp, at(t));
  }
  auto angle_error = [](const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
  };
  for (const double t : {0.8, 1.5, 2.2}) {
    const auto stamp = static_cast<std::int64_t>(std::llround(t * 1e9));
    EXPECT_LT((clean.pose_at(stamp)->translation() - at(t).translation()).norm(), 0.002) << t;
    // Not smoothed: 0.0005 · √2 ≈ 0.0007 rad off; tilt only: the yaw's 0.0005 stays.
    EXPECT_NEAR(angle_error(*noisy_raw.pose_at(stamp), at(t)), noise * std::sqrt(2.0), 1e-5) << t;
    EXPECT_NEAR(angle_error(*noisy.pose_at(stamp), at(t)), noise, 1e-5) << t;
    EXPECT_LT(angle_error(*clean.pose_at(stamp), at(t)), 1e-5) << t;
    // All of it: the alternating noise averages out over 101 samples; a steady turn is followed.
    EXPECT_LT(angle_error(*noisy_full.pose_at(stamp), at(t)), 0.0001) << t;
    EXPECT_LT(angle_error(*clean_full.pose_at(stamp), at(t)), 1e-5) << t;
  }
  // The newest end (one-sided): still on the corner, not lagging it.
  EXPECT_LT((clean.pose_at(3'000'000'000)->translation() - at(3.0).translation()).norm(), 0.01);
  EXPECT_LT(angle_error(*clean_full.pose_at(3'000'000'000), at(3.0)), 0.001);
}

// Where a corner begins the yaw rate steps from 0 to ω. A fit over ±w rounds the heading off
// there by 3/16·w·ω/2 (0.0225 rad for ±0.5 s and 0.48 rad/s: fit ω·max(0, τ) by a + b·τ + c·τ²
// over [−w, w]); the tilt fit leaves the heading as measured and still averages the roll noise
// — also on a 5 % grade, where the turn is about the world's vertical, not the body's z axis
// (taking the body's x and y as the tilt would carry 0.05 of the rounding into it, ~1 mrad).
TEST(Trajectory, TiltSmoothingKeepsTheHeadingStepWhereACornerBegins) {
  const double omega = 0.48, grade = 0.05, noise = 0.0005, t_corner = 1.5;
  auto truth = [&](double t) {
    const double yaw = t > t_corner ? omega * (t - t_corner) : 0.0;
    return Eigen::Matrix3d(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(-grade, Eigen::Vector3d::UnitY()));
  };
  TrajectoryConfig full;
  full.attitude_smoothing = AttitudeSmoothing::kFull;
  Trajectory tilt, all(full);
  for (int i = 0; i <= 300; ++i) {
    const double t = i * 0.01;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(3.87 * t, 0.0, 40.0 + 3.87 * grade * t);
    T.linear() = truth(t) * Eigen::AngleAxisd(i % 2 == 0 ? noise : -noise, Eigen::Vector3d::UnitX()).toRotationMatrix();
    const auto stamp = static_cast<std::int64_t>(i) * 10'000'000;
    tilt.append(stamp, T);
    all.append(stamp, T);
  }
  auto angle_error = [&](const Trajectory& traj, double t) {
    const Eigen::Matrix3d R = traj.pose_at(static_cast<std::int64_t>(std::llround(t * 1e9)))->linear();
    return Eigen::AngleAxisd(R.transpose() * truth(t)).angle();
  };
  for (const double t : {1.3, 1.5, 1.7}) EXPECT_LT(angle_error(tilt, t), 1e-4) << t;
  EXPECT_NEAR(angle_error(all, t_corner), 3.0 / 16.0 * 0.5 * omega / 2.0, 0.002);
}

TEST(Trajectory, RejectsNonIncreasingTimesAndNonFinitePoses) {
  Trajectory traj;
  EXPECT_TRUE(traj.append(10, Eigen::Isometry3d::Identity()));
  EXPECT_FALSE(traj.append(10, Eigen::Isometry3d::Identity()));
  EXPECT_FALSE(traj.append(5, Eigen::Isometry3d::Identity()));
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.translation().x() = std::nan("");
  EXPECT_FALSE(traj.append(20, bad));
  EXPECT_EQ(traj.size(), 1u);
  EXPECT_FALSE(Trajectory{}.pose_at(0));
}

// The smoothed pose of every sample against a second implementation: a least-squares fit by QR
// of the samples within ±w of it that the trajectory had when the last one was appended (all
// of the window in the middle, one-sided at the newest end), positions and — with attitude
// smoothing — rotation vectors in the tangent space at the sample (for the tilt, their two
// coordinates across the sample's vertical). Irregular 100 Hz stamps with
// a 0.2 s dropout and 3 s at 20 Hz, so windows open and close unevenly and some hold fewer
// samples than the minimum (those keep the sample as it was).
TEST(Trajectory, EachSmoothedSampleIsTheFitOfItsWindow) {
  for (const AttitudeSmoothing mode : {AttitudeSmoothing::kOff, AttitudeSmoothing::kTilt, AttitudeSmoothing::kFull}) {
    const bool attitude = mode != AttitudeSmoothing::kOff;
    TrajectoryConfig config;
    config.attitude_smoothing = mode;
    Trajectory traj(config);
    std::vector<std::int64_t> stamps;
    std::vector<Eigen::Isometry3d> poses;
    std::uint32_t seed = 7;
    auto noise = [&] {  // uniform in [−1, 1)
      seed = seed * 1664525U + 1013904223U;
      return static_cast<double>(seed >> 8) / static_cast<double>(1U << 23) - 1.0;
    };
    std::int64_t stamp = 0;
    for (int i = 0; i < 400; ++i) {
      const std::int64_t step = i == 100 ? 200'000'000 : (i >= 200 && i < 260 ? 50'000'000 : 10'000'000);
      stamp += step + static_cast<std::int64_t>(2'000'000 * noise());
      const double t = static_cast<double>(stamp) * 1e-9;
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = Eigen::Vector3d(5.0 * std::sin(0.4 * t), 3.0 * t, 40.0) + 0.02 * Eigen::Vector3d(noise(), noise(), noise());
      T.linear() = (Eigen::AngleAxisd(0.4 * t + 0.001 * noise(), Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(0.001 * noise(), Eigen::Vector3d::UnitX()))
                       .toRotationMatrix();
      ASSERT_TRUE(traj.append(stamp, T));
      stamps.push_back(stamp);
      poses.push_back(T);
    }
    const std::int64_t w = config.smoothing_half_window_ns;
    int fitted = 0;
    for (std::size_t i = 0; i < stamps.size(); ++i) {
      std::vector<std::size_t> window;
      for (std::size_t j = 0; j < stamps.size(); ++j) {
        if (stamps[j] >= stamps[i] - w && stamps[j] <= stamps[i] + w) window.push_back(j);
      }
      const Eigen::Quaterniond qi(poses[i].linear());
      Eigen::Vector3d t_expected = poses[i].translation();
      Eigen::Quaterniond q_expected = qi;
      // The tilt: the rotation vector's coordinates along two horizontal axes of the sample's
      // frame (orthogonal to its vertical u), fitted, and put back together.
      const Eigen::Vector3d u = qi.conjugate() * Eigen::Vector3d::UnitZ();
      const Eigen::Vector3d e1 = u.unitOrthogonal(), e2 = u.cross(e1);
      if (window.size() >= static_cast<std::size_t>(config.smoothing_min_samples)) {
        Eigen::MatrixXd A(window.size(), 3), X(window.size(), 6);
        for (std::size_t k = 0; k < window.size(); ++k) {
          const std::size_t j = window[k];
          const double tau = static_cast<double>(stamps[j] - stamps[i]) * 1e-9;
          A.row(static_cast<Eigen::Index>(k)) << 1.0, tau, tau * tau;
          const Eigen::AngleAxisd r(qi.conjugate() * Eigen::Quaterniond(poses[j].linear()));
          const Eigen::Vector3d rv = r.angle() * r.axis();
          if (mode == AttitudeSmoothing::kTilt) {
            X.row(static_cast<Eigen::Index>(k)) << poses[j].translation().transpose(), rv.dot(e1), rv.dot(e2), 0.0;
          } else {
            X.row(static_cast<Eigen::Index>(k)) << poses[j].translation().transpose(), rv.transpose();
          }
        }
        const Eigen::MatrixXd coefficients = A.householderQr().solve(X);
        t_expected = coefficients.block<1, 3>(0, 0).transpose();
        if (attitude) {
          const Eigen::Vector3d r = mode == AttitudeSmoothing::kTilt
                                        ? Eigen::Vector3d(coefficients(0, 3) * e1 + coefficients(0, 4) * e2)
                                        : Eigen::Vector3d(coefficients.block<1, 3>(0, 3).transpose());
          if (r.norm() > 0.0) q_expected = qi * Eigen::Quaterniond(Eigen::AngleAxisd(r.norm(), r / r.norm()));
        }
        ++fitted;
      }
      const auto pose = traj.pose_at(stamps[i]);
      ASSERT_TRUE(pose);
      expect_near(pose->translation(), t_expected, 1e-7);
      EXPECT_LT(Eigen::AngleAxisd(pose->linear().transpose() * q_expected.toRotationMatrix()).angle(), 1e-7)
          << i << " " << static_cast<int>(mode);
    }
    EXPECT_GT(fitted, 300);
    EXPECT_LT(fitted, 350);  // the 20 Hz stretch has too few
  }
}

}  // namespace
}  // namespace terrascope
