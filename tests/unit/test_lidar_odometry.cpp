// LiDAR odometry on analytic scenes whose true motion is known: a yard of boxes on a ground
// plane (well constrained), a featureless corridor (degenerate along its axis), and sweeps
// measured while the sensor moves (deskew). Every expected pose is the trajectory the test
// drives the sensor along, not a number the odometry produced once.

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "core/odometry/lidar_odometry.hpp"
#include "core/odometry/se3.hpp"

namespace terrascope::odometry {
namespace {

// The scene as rectangles; each sweep samples fresh random points on them (a real sensor never
// measures the same surface points twice, and a fixed lattice would let ICP snap to itself).
struct Rectangle {
  Eigen::Vector3d corner, u, v;
};
struct Scene {
  std::vector<Rectangle> faces;
};

void add_rectangle(Scene& s, const Eigen::Vector3d& corner, const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
  s.faces.push_back({corner, u, v});
}

void add_box(Scene& s, const Eigen::Vector3d& min, const Eigen::Vector3d& size) {
  const Eigen::Vector3d ex(size.x(), 0, 0), ey(0, size.y(), 0), ez(0, 0, size.z());
  add_rectangle(s, min, ex, ez);
  add_rectangle(s, min + ey, ex, ez);
  add_rectangle(s, min, ey, ez);
  add_rectangle(s, min + ex, ey, ez);
  add_rectangle(s, min + ez, ex, ey);
}

// Ground from −L to L and boxes of varied sizes scattered over it (seeded), the drive's lane
// kept free.
Scene yard(double half_m = 60.0) {
  Scene s;
  add_rectangle(s, {-half_m, -half_m, 0.0}, {2 * half_m, 0, 0}, {0, 2 * half_m, 0});
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> pos(-half_m + 5, half_m - 5), dim(1.0, 6.0);
  for (int k = 0; k < 120; ++k) {
    const Eigen::Vector3d min(pos(rng), pos(rng), 0.0);
    if (std::abs(min.y()) < 8.0) continue;
    add_box(s, min, {dim(rng), dim(rng), dim(rng)});
  }
  return s;
}

// A straight corridor along x: floor, ceiling and two walls, nothing else.
Scene corridor() {
  Scene s;
  add_rectangle(s, {-80, -3, 0}, {160, 0, 0}, {0, 6, 0});
  add_rectangle(s, {-80, -3, 4}, {160, 0, 0}, {0, 6, 0});
  add_rectangle(s, {-80, -3, 0}, {160, 0, 0}, {0, 0, 4});
  add_rectangle(s, {-80, 3, 0}, {160, 0, 0}, {0, 0, 4});
  return s;
}

// Random points on the scene's faces, about one per `area_per_point` m², near `center`.
std::vector<Eigen::Vector3d> sample(const Scene& scene, const Eigen::Vector3d& center, double radius,
                                    double area_per_point, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Eigen::Vector3d> out;
  for (const Rectangle& f : scene.faces) {
    // Only the part of a big face near the sensor: sample its bounding square around the centre.
    const double lu = f.u.norm(), lv = f.v.norm();
    const Eigen::Vector3d du = f.u / lu, dv = f.v / lv;
    const Eigen::Vector3d rel = center - f.corner;
    const double u0 = std::clamp(rel.dot(du) - radius, 0.0, lu), u1 = std::clamp(rel.dot(du) + radius, 0.0, lu);
    const double v0 = std::clamp(rel.dot(dv) - radius, 0.0, lv), v1 = std::clamp(rel.dot(dv) + radius, 0.0, lv);
    const double area = (u1 - u0) * (v1 - v0);
    if (area <= 0.0) continue;
    const auto n = static_cast<std::size_t>(area / area_per_point);
    for (std::size_t i = 0; i < n; ++i) {
      out.push_back(f.corner + du * (u0 + (u1 - u0) * unit(rng)) + dv * (v0 + (v1 - v0) * unit(rng)));
    }
  }
  return out;
}

// The true pose at time t (seconds) of a sensor 1.8 m up, driving at `speed` along a gentle
// S-curve with a yaw rate of up to 0.15 rad/s; with `accel` > 0 it starts from rest (not
// turning either) and speeds up at that rate until it reaches `speed`.
Eigen::Isometry3d truth_at(double t, double speed, double accel = 0.0) {
  const auto heading = [accel](double s) { return accel > 0.0 ? 0.3 * (1.0 - std::cos(0.5 * s)) : 0.3 * std::sin(0.5 * s); };
  const double yaw = heading(t);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  // Position integrated from heading: x' = v cos(yaw), y' = v sin(yaw) (fine Riemann sum).
  double x = 0.0, y = 0.0;
  const int steps = 2000;
  for (int k = 0; k < steps; ++k) {
    const double tk = t * (k + 0.5) / steps;
    const double a = heading(tk);
    const double v = accel > 0.0 ? std::min(speed, accel * tk) : speed;
    x += v * std::cos(a) * t / steps;
    y += v * std::sin(a) * t / steps;
  }
  T.translation() = Eigen::Vector3d(x, y, 1.8);
  return T;
}

// A sweep as a spinning sensor measures it: the scene's points within range, each taken at the
// time the beam passes its azimuth (`firings` of them across `period_s`), in the sensor frame
// of that time. With moving = false every point is taken at the sweep's reference time.
struct SweepData {
  std::vector<LidarPoint> points;
  std::vector<FiringSpan> firings;
  std::int64_t stamp_ns = 0;
};

SweepData measure(const Scene& scene, const std::function<Eigen::Isometry3d(double)>& pose, double t0_s,
                  double period_s, bool moving, double noise_m = 0.01, std::uint32_t seed = 1) {
  constexpr std::size_t kFirings = 36;
  SweepData out;
  out.stamp_ns = static_cast<std::int64_t>(std::llround(t0_s * 1e9));
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, noise_m);
  // Firings span [t0, t0 + period): the reference time is the sweep's start. A point belongs to
  // the firing whose azimuth sector holds it (seen from the reference pose).
  std::vector<Eigen::Isometry3d> inverse(kFirings);
  for (std::size_t f = 0; f < kFirings; ++f) {
    inverse[f] = (moving ? pose(t0_s + period_s * double(f) / kFirings) : pose(t0_s)).inverse();
  }
  std::vector<std::vector<LidarPoint>> by_firing(kFirings);
  const std::vector<Eigen::Vector3d> world = sample(scene, pose(t0_s).translation(), 70.0, 0.15, rng);
  for (const Eigen::Vector3d& w : world) {
    const Eigen::Vector3d ref = inverse[0] * w;
    const double r0 = ref.norm();
    if (r0 < 1.0 || r0 > 70.0) continue;
    const double az = std::atan2(ref.y(), ref.x()) + std::numbers::pi;  // [0, 2π]
    const std::size_t f = std::min(kFirings - 1, static_cast<std::size_t>(az / (2 * std::numbers::pi) * kFirings));
    const Eigen::Vector3d p = inverse[f] * w;
    const Eigen::Vector3d m = p + p.normalized() * noise(rng);
    by_firing[f].push_back({static_cast<float>(m.x()), static_cast<float>(m.y()), static_cast<float>(m.z()), 0.5F});
  }
  for (std::size_t f = 0; f < kFirings; ++f) {
    FiringSpan span;
    // Taken at an instant, a sweep's firings all carry its time.
    const double tf = moving ? t0_s + period_s * double(f) / kFirings : t0_s;
    span.stamp_ns = static_cast<std::int64_t>(std::llround(tf * 1e9));
    span.begin = static_cast<std::uint32_t>(out.points.size());
    out.points.insert(out.points.end(), by_firing[f].begin(), by_firing[f].end());
    span.end = static_cast<std::uint32_t>(out.points.size());
    out.firings.push_back(span);
  }
  return out;
}

SweepInput input_of(const SweepData& d) { return SweepInput{d.stamp_ns, d.points, d.firings}; }

double rotation_error_rad(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
}

TEST(Se3, ExpAndLogAreInverses) {
  Vector6d xi;
  xi << 0.3, -1.2, 0.5, 0.2, -0.4, 1.1;
  const Eigen::Isometry3d T = exp_se3(xi);
  EXPECT_LT((log_se3(T) - xi).norm(), 1e-9);
  // A pure rotation about z by 90° turns x into y; its translation part is zero.
  Vector6d r = Vector6d::Zero();
  r[5] = std::numbers::pi / 2;
  EXPECT_LT((exp_se3(r) * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  // exp of a small motion is the motion to first order.
  Vector6d small;
  small << 1e-7, 2e-7, -1e-7, 3e-8, -2e-8, 1e-8;
  EXPECT_LT((exp_se3(small).translation() - small.head<3>()).norm(), 1e-13);
}

TEST(LocalMap, FindsTheNearestPointAcrossVoxelFaces) {
  LocalMap map(LocalMapConfig{.voxel_size_m = 1.0, .max_points_per_voxel = 20, .radius_m = 100.0});
  const std::vector<Eigen::Vector3d> pts = {{0.95, 0.5, 0.5}, {1.2, 0.5, 0.5}, {5.0, 5.0, 5.0}};
  map.add(pts);
  // The query at 1.05 lies in voxel 1; the point at 0.95 (voxel 0) is nearer than 1.2's.
  const auto nn = map.nearest({1.05, 0.5, 0.5}, 1.0);
  ASSERT_TRUE(nn);
  EXPECT_NEAR(nn->point.x(), 0.95, 1e-6);
  EXPECT_NEAR(nn->distance_sq, 0.01, 1e-6);
  EXPECT_FALSE(map.nearest({3.0, 3.0, 3.0}, 1.0));  // nothing within 1 m
  EXPECT_FALSE(map.nearest({std::numeric_limits<double>::quiet_NaN(), 0, 0}, 1.0));
  // A voxel keeps at most its cap of points.
  LocalMap capped(LocalMapConfig{.voxel_size_m = 1.0, .max_points_per_voxel = 3, .radius_m = 100.0});
  const std::vector<Eigen::Vector3d> many(10, Eigen::Vector3d(0.5, 0.5, 0.5));
  capped.add(many);
  EXPECT_EQ(capped.point_count(), 3U);
  // Voxels beyond the radius go; points far from the origin keep their precision.
  LocalMap far(LocalMapConfig{.voxel_size_m = 1.0, .max_points_per_voxel = 20, .radius_m = 10.0});
  const std::vector<Eigen::Vector3d> spread = {{0, 0, 0}, {50, 0, 0}, {123456.789, 0.25, 0.5}};
  far.add(spread);
  EXPECT_EQ(far.voxel_count(), 3U);
  const auto precise = far.nearest({123456.789, 0.25, 0.5}, 0.1);
  ASSERT_TRUE(precise);
  EXPECT_LT(std::sqrt(precise->distance_sq), 1e-5);
  far.remove_far_from({0, 0, 0});
  EXPECT_EQ(far.voxel_count(), 1U);
  EXPECT_TRUE(far.nearest({0.1, 0, 0}, 0.5));
}

TEST(LocalMap, APlaneIsFoundWithItsNormal) {
  LocalMap map;
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 4; ++j) pts.emplace_back(0.1 + 0.2 * i, 0.1 + 0.2 * j, 0.3);
  map.add(pts);
  const auto plane = map.plane_at({0.5, 0.5, 0.3});
  ASSERT_TRUE(plane);
  EXPECT_NEAR(std::abs(plane->normal.z()), 1.0, 1e-9);
  EXPECT_NEAR(plane->centroid.z(), 0.3, 1e-6);
  // A 5 × 4 grid of spacing d: variances (n² − 1)/12 · d² along each side, none across: planarity
  // (λ_mid − λ_min) / λ_max = (16 − 1) / (25 − 1), thinness 1 − λ_min / λ_mid = 1.
  EXPECT_NEAR(plane->planarity, 15.0 / 24.0, 1e-6);
  EXPECT_NEAR(plane->thinness, 1.0, 1e-6);
  // Points along a line (one ring's arc, straightened): no plane's worth of spread.
  LocalMap line_map;
  std::vector<Eigen::Vector3d> line;
  for (int i = 0; i < 8; ++i) line.emplace_back(0.05 + 0.1 * i, 0.5, 0.3);
  line_map.add(line);
  const auto l = line_map.plane_at({0.5, 0.5, 0.3});
  ASSERT_TRUE(l);
  EXPECT_NEAR(l->planarity, 0.0, 1e-6);
}

TEST(VoxelDownsample, KeepsTheFirstPointOfEachVoxel) {
  const std::vector<Eigen::Vector3d> pts = {{0.1, 0.1, 0.1}, {0.2, 0.2, 0.2}, {1.5, 0, 0}, {-0.1, 0, 0},
                                            {std::numeric_limits<double>::infinity(), 0, 0}};
  const auto out = voxel_downsample(pts, 1.0);
  ASSERT_EQ(out.size(), 3U);
  EXPECT_EQ(out[0], pts[0]);
  EXPECT_EQ(out[1], pts[2]);
  EXPECT_EQ(out[2], pts[3]);
}

// The sensor drives 8 s through the yard at 5 m/s; sweeps taken at an instant (no skew).
// The odometry's poses follow the truth: relative to the first pose, within 0.5 % of the path
// and 0.5° at the end (KISS-ICP's class on a scene this clean should do far better).
TEST(LidarOdometry, FollowsADriveThroughAYard) {
  const Scene scene = yard();
  const auto pose = [](double t) { return truth_at(t, 5.0); };
  LidarOdometry odometry(OdometryConfig{}, pose(0.0));
  std::size_t registered = 0, degenerate = 0;
  Eigen::Isometry3d last = Eigen::Isometry3d::Identity();
  double t = 0.0;
  for (int k = 0; k < 80; ++k, t += 0.1) {
    const SweepData d = measure(scene, pose, t, 0.1, false, 0.01, static_cast<std::uint32_t>(k + 1));
    const SweepEstimate e = odometry.process(input_of(d));
    if (k == 0) {
      EXPECT_EQ(e.status, SweepStatus::kFirst);
    }
    registered += is_registered(e.status) ? 1U : 0U;
    degenerate += e.status == SweepStatus::kDegenerate ? 1U : 0U;
    last = e.T_map_lidar;
    EXPECT_LT((e.T_map_lidar.translation() - pose(t).translation()).norm(), 0.1) << "sweep " << k << ": " << to_string(e.status) << ", " << e.quality.iterations << " iterations, "
        << e.quality.correspondences << " of " << e.quality.points_used << " points matched";
  }
  EXPECT_EQ(registered, 79U);
  EXPECT_EQ(degenerate, 0U);
  const double path = 5.0 * (t - 0.1);
  const Eigen::Isometry3d truth = pose(t - 0.1);
  EXPECT_LT((last.translation() - truth.translation()).norm(), 0.005 * path);
  EXPECT_LT(rotation_error_rad(last, truth), 0.5 * std::numbers::pi / 180);
}

// Sweeps measured while moving, up to 15 m/s (from rest at 5 m/s²): 1.5 m of travel within each
// sweep. With deskewing the odometry stays on the truth; without it, the same sweeps land
// visibly worse.
TEST(LidarOdometry, DeskewingUndoesTheMotionWithinASweep) {
  const Scene scene = yard(90.0);
  const auto pose = [](double t) { return truth_at(t, 15.0, 5.0); };
  const auto run = [&](bool deskew) {
    OdometryConfig config;
    config.deskew = deskew;
    LidarOdometry odometry(config, pose(0.0));
    double worst = 0.0;
    for (int k = 0; k < 45; ++k) {
      const double t = 0.1 * k;
      const SweepData d = measure(scene, pose, t, 0.1, true, 0.01, static_cast<std::uint32_t>(k + 1));
      const SweepEstimate e = odometry.process(input_of(d));
      worst = std::max(worst, (e.T_map_lidar.translation() - pose(t).translation()).norm());
    }
    return worst;
  };
  const double with = run(true);
  const double without = run(false);
  EXPECT_LT(with, 0.15);
  EXPECT_GT(without, 2.0 * with);
}

// A corridor of four planes says nothing about motion along its axis: flagged on at least 90 %
// of the sweeps (the first ones meet a map of one sweep), the weak direction is the axis, and the pose along it is the motion model's.
TEST(LidarOdometry, ACorridorIsFlaggedDegenerateAlongItsAxis) {
  const Scene scene = corridor();
  const auto pose = [](double t) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(2.0 * t - 20.0, 0.0, 1.5);
    return T;
  };
  LidarOdometry odometry(OdometryConfig{}, pose(0.0));
  std::size_t flagged = 0, registered = 0;
  for (int k = 0; k < 30; ++k) {
    const double t = 0.1 * k;
    const SweepEstimate e = odometry.process(input_of(measure(scene, pose, t, 0.1, false)));
    if (!is_registered(e.status)) continue;
    ++registered;
    if (e.status == SweepStatus::kDegenerate) {
      ++flagged;
      EXPECT_GT(std::abs(e.quality.weakest_direction.x()), 0.95) << "sweep " << k;
    }
    // Across the corridor and in height the walls hold it.
    EXPECT_NEAR(e.T_map_lidar.translation().y(), 0.0, 0.05);
    EXPECT_NEAR(e.T_map_lidar.translation().z(), 1.5, 0.05);
  }
  EXPECT_EQ(registered, 29U);
  EXPECT_GE(10 * flagged, 9 * registered);  // at least 90 %
}

TEST(LidarOdometry, BadSweepsAreCountedAndTheTrajectoryGoesOn) {
  const Scene scene = yard();
  const auto pose = [](double t) { return truth_at(t, 5.0); };
  LidarOdometry odometry(OdometryConfig{}, pose(0.0));
  for (int k = 0; k < 10; ++k) odometry.process(input_of(measure(scene, pose, 0.1 * k, 0.1, false)));
  // A sweep of NaNs, and one of three points: too few points, the prediction stands.
  SweepData nan = measure(scene, pose, 1.0, 0.1, false);
  for (LidarPoint& p : nan.points) p.x_m = std::numeric_limits<float>::quiet_NaN();
  const SweepEstimate a = odometry.process(input_of(nan));
  EXPECT_EQ(a.status, SweepStatus::kTooFewPoints);
  EXPECT_LT((a.T_map_lidar.translation() - pose(1.0).translation()).norm(), 0.1);
  SweepData few = measure(scene, pose, 1.1, 0.1, false);
  few.points.resize(3);
  few.firings = {FiringSpan{few.stamp_ns, 0, 3}};
  EXPECT_EQ(odometry.process(input_of(few)).status, SweepStatus::kTooFewPoints);
  // Time running backwards: ignored, nothing changes.
  const Eigen::Isometry3d before = odometry.pose();
  const SweepEstimate back = odometry.process(input_of(measure(scene, pose, 0.5, 0.1, false)));
  EXPECT_EQ(back.status, SweepStatus::kTimeNotIncreasing);
  EXPECT_TRUE(odometry.pose().isApprox(before));
  // And the drive goes on, on the truth.
  for (int k = 12; k < 20; ++k) {
    const SweepEstimate e = odometry.process(input_of(measure(scene, pose, 0.1 * k, 0.1, false)));
    EXPECT_TRUE(is_registered(e.status)) << "sweep " << k << ": " << to_string(e.status);
    EXPECT_LT((e.T_map_lidar.translation() - pose(0.1 * k).translation()).norm(), 0.1) << "sweep " << k;
  }
}

}  // namespace
}  // namespace terrascope::odometry
