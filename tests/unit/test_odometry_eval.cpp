// The KITTI odometry metric on trajectories whose errors are known by construction.

#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "core/eval/odometry_eval.hpp"

namespace terrascope {
namespace {

std::vector<Eigen::Isometry3d> straight(std::size_t n, double step_m, double yaw_per_step_rad = 0.0) {
  std::vector<Eigen::Isometry3d> out;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < n; ++i) {
    out.push_back(T);
    Eigen::Isometry3d d = Eigen::Isometry3d::Identity();
    d.translation() = Eigen::Vector3d(step_m, 0, 0);
    d.linear() = Eigen::AngleAxisd(yaw_per_step_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    T = T * d;
  }
  return out;
}

TEST(OdometryEval, AScaleErrorIsItsPercentage) {
  // 600 m in 1 m steps; the estimate's steps 1.01 m: every segment 1 % too long, no rotation.
  const auto truth = straight(601, 1.0);
  const auto est = straight(601, 1.01);
  const OdometryScores s = score_odometry(est, truth);
  EXPECT_NEAR(s.path_m, 600.0, 1e-9);
  // Segments start every 10th pose: 100 m from 51 starts (0…500), 200 m from 41, 300 m 31, 400 m 21.
  EXPECT_EQ(s.segments, 51U + 41U + 31U + 21U);
  EXPECT_NEAR(s.translation_percent, 1.0, 1e-9);
  EXPECT_NEAR(s.rotation_deg_per_100m, 0.0, 1e-9);
  EXPECT_NEAR(s.end_position_m, 6.0, 1e-9);
  EXPECT_NEAR(s.worst_horizontal_first_half_m, 3.0, 1e-9);  // pose 300 (the first half: 0…300)
}

TEST(OdometryEval, AHeadingDriftIsItsDegreesPerHundredMetres) {
  // The truth straight, the estimate turning 0.005° a metre: 0.5° per 100 m of rotation error.
  const double rate = 0.005 * std::numbers::pi / 180.0;
  const auto truth = straight(601, 1.0);
  const auto est = straight(601, 1.0, rate);
  const OdometryScores s = score_odometry(est, truth);
  EXPECT_NEAR(s.rotation_deg_per_100m, 0.5, 1e-6);
  // Over a segment of L steps the estimate, in the frame of its first pose, ends at the sum of its
  // L unit steps turned 0, rate, 2·rate, …; the truth at (L, 0). err = dt⁻¹·de, dt a pure
  // translation: its translation is the difference.
  double expected = 0.0;
  for (const double L : {100.0, 200.0, 300.0, 400.0}) {
    Eigen::Vector2d end = Eigen::Vector2d::Zero();
    for (int k = 0; k < static_cast<int>(L); ++k) end += Eigen::Vector2d(std::cos(k * rate), std::sin(k * rate));
    const double e = (end - Eigen::Vector2d(L, 0.0)).norm() / L;
    const std::size_t starts = L == 100.0 ? 51 : L == 200.0 ? 41 : L == 300.0 ? 31 : 21;
    expected += e * static_cast<double>(starts);
  }
  expected = 100.0 * expected / (51.0 + 41.0 + 31.0 + 21.0);
  EXPECT_NEAR(s.translation_percent, expected, 1e-3);
}

}  // namespace
}  // namespace terrascope
