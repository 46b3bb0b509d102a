#include "core/odometry/odometry_navigator.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

#include "core/geometry/pose.hpp"

namespace terrascope::odometry {
namespace {

bool finite_fix(const NavSample& n) {
  return std::isfinite(n.lat_deg) && std::isfinite(n.lon_deg) && std::isfinite(n.alt_m) && std::isfinite(n.roll_rad) &&
         std::isfinite(n.pitch_rad) && std::isfinite(n.yaw_rad) && on_earth({n.lat_deg, n.lon_deg, n.alt_m});
}

}  // namespace

OdometryNavigator::OdometryNavigator(const NavigatorConfig& config) : config_(config) {}

OdometryNavigator::Anchor OdometryNavigator::set_anchor(const SensorBatch& batch) {
  T_imu_lidar_ = batch.rig ? batch.rig->T_imu_lidar : Eigen::Isometry3d::Identity();
  const std::int64_t t0 = batch.stamp_ns;
  std::vector<NavSample> samples;
  for (const auto* list : {&batch.nav, &batch.nav_ahead}) {
    for (const NavSample& n : *list) {
      if (finite_fix(n) && (n.content & nav_content::kHorizontal) != 0) samples.push_back(n);
    }
  }
  // A log whose first batch holds no fix: the first fix after it, for the map's origin (the first
  // pose is then known only as well as the robot can have moved meanwhile).
  if (samples.empty() && config_.anchor_hint && finite_fix(*config_.anchor_hint)) samples.push_back(*config_.anchor_hint);
  std::sort(samples.begin(), samples.end(), [](const NavSample& a, const NavSample& b) { return a.stamp_ns < b.stamp_ns; });
  Geodetic anchor{0.0, 0.0, 0.0};
  Anchor out;
  Eigen::Isometry3d T_world_imu = Eigen::Isometry3d::Identity();
  bool placed = false;
  // The INS's pose at the sweep, interpolated between its samples around it.
  std::vector<NavSample> full;
  std::copy_if(samples.begin(), samples.end(), std::back_inserter(full), [](const NavSample& n) { return has_full_pose(n); });
  if (!full.empty()) {
    const LocalTangentPlane around(Geodetic{full.front().lat_deg, full.front().lon_deg, full.front().alt_m});
    Trajectory trajectory;
    for (const NavSample& n : full) trajectory.append(n.stamp_ns, pose_from_nav(n, around));
    if (const auto T = trajectory.pose_at(t0)) {
      anchor = around.to_geodetic(T->translation());
      T_world_imu.linear() = T->linear();  // the frames' axes differ by micro-radians over metres
      placed = true;
      out.heading = true;
      out.position_sigma_m = 0.5;
    }
  }
  if (!placed && !samples.empty()) {
    // The latest fix at or before the sweep, else the first after it.
    auto it = std::upper_bound(samples.begin(), samples.end(), t0,
                               [](std::int64_t t, const NavSample& n) { return t < n.stamp_ns; });
    const NavSample& n = it == samples.begin() ? samples.front() : *std::prev(it);
    anchor = Geodetic{n.lat_deg, n.lon_deg, (n.content & nav_content::kAltitude) != 0 ? n.alt_m : 0.0};
    const bool tilt = (n.content & nav_content::kTilt) != 0;
    const bool yaw = (n.content & (nav_content::kHeading | nav_content::kCourse)) != 0;
    T_world_imu.linear() = attitude_from_oxts(tilt ? n.roll_rad : 0.0, tilt ? n.pitch_rad : 0.0, yaw ? n.yaw_rad : 0.0);
    out.heading = yaw;
    // The fix's own σ, and however far the robot can have gone between the fix and the sweep.
    const double dt_s = std::abs(static_cast<double>(n.stamp_ns - t0)) * 1e-9;
    out.position_sigma_m = std::max(n.pos_accuracy_m > 0.0 ? n.pos_accuracy_m : config_.default_fix_sigma_m, 0.5) +
                           dt_s * kMaxRobotSpeedMps;
  }
  world_.emplace(anchor);
  odometry_.emplace(config_.odometry, T_world_imu * T_imu_lidar_);
  return out;
}

void OdometryNavigator::feed_fusion(const SensorBatch& batch) {
  // A sample stamped far after the sweep (a forged or broken stamp) would make every genuine one
  // after it look already fed: it goes to the fusion, which refuses and counts it, but does not
  // move the mark.
  const std::int64_t ahead = batch.stamp_ns + static_cast<std::int64_t>(config_.fusion.max_ahead_s * 1e9);
  for (const NavSample& n : batch.nav) {
    if (last_fed_ns_ && n.stamp_ns <= *last_fed_ns_) continue;  // batches' samples overlap
    if (n.stamp_ns <= ahead) last_fed_ns_ = n.stamp_ns;
    if ((n.content & nav_content::kHorizontal) != 0) {
      GnssFix fix;
      fix.stamp_ns = n.stamp_ns;
      fix.altitude = (n.content & nav_content::kAltitude) != 0;
      const bool finite = std::isfinite(n.lat_deg) && std::isfinite(n.lon_deg) && std::isfinite(n.alt_m) &&
                          on_earth({n.lat_deg, n.lon_deg, fix.altitude ? n.alt_m : 0.0});
      fix.position_m = finite ? world_->to_enu({n.lat_deg, n.lon_deg, fix.altitude ? n.alt_m : world_->anchor().alt_m})
                              : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
      fix.sigma_h_m = n.pos_accuracy_m > 0.0 ? n.pos_accuracy_m : config_.default_fix_sigma_m;
      fix.sigma_v_m = 2.0 * fix.sigma_h_m;
      fusion_->add_fix(fix);
    }
    const bool tilt = (n.content & nav_content::kTilt) != 0;
    const bool heading = (n.content & nav_content::kHeading) != 0;
    const double speed = std::hypot(n.vel_north_mps, n.vel_east_mps);
    const bool course = (n.content & nav_content::kCourse) != 0 && (n.content & nav_content::kVelocity) != 0 &&
                        speed >= config_.fusion.course_min_speed_mps;
    if ((tilt || heading || course) && std::isfinite(n.roll_rad) && std::isfinite(n.pitch_rad) && std::isfinite(n.yaw_rad)) {
      AttitudeMeasurement a;
      a.stamp_ns = n.stamp_ns;
      a.R_world_imu = attitude_from_oxts(tilt ? n.roll_rad : 0.0, tilt ? n.pitch_rad : 0.0, n.yaw_rad);
      a.tilt = tilt;
      a.heading = heading || course;
      a.sigma_heading_rad = heading ? a.sigma_heading_rad : config_.fusion.course_sigma_rad;
      fusion_->add_attitude(a);
    }
  }
}

std::vector<NavSample> OdometryNavigator::samples_of(const SensorBatch& batch, const SweepEstimate& e) const {
  std::vector<std::int64_t> times;
  const auto& firings = batch.lidar.firings;
  if (firings.empty()) {
    times.push_back(batch.stamp_ns);
  } else {
    times = {firings.front().stamp_ns, firings[firings.size() / 2].stamp_ns, firings.back().stamp_ns};
  }
  std::vector<NavSample> out;
  std::int64_t after = last_sample_ns_.value_or(std::numeric_limits<std::int64_t>::min());
  const Eigen::Isometry3d T_lidar_imu = T_imu_lidar_.inverse();
  for (const std::int64_t t : times) {
    if (t <= after) continue;
    after = t;
    const double dt = static_cast<double>(t - e.stamp_ns) * 1e-9;
    const Eigen::Isometry3d T_world_lidar = e.T_map_lidar * exp_se3(e.velocity * dt);
    out.push_back(nav_from_pose(t, T_world_lidar * T_lidar_imu, *world_));
  }
  return out;
}

Placement OdometryNavigator::navigate(SensorBatch& batch) {
  if (!world_) {
    const Anchor anchor = set_anchor(batch);
    if (config_.mode == NavigationMode::kFused) {
      fusion_.emplace(config_.fusion, T_imu_lidar_, anchor.heading, anchor.position_sigma_m);
    }
  }
  SweepEstimate e = odometry_->process(SweepInput{batch.stamp_ns, batch.lidar.points, batch.lidar.firings});
  if (fusion_) {
    if (e.status != SweepStatus::kTimeNotIncreasing) {
      fusion_->add_sweep(e.stamp_ns, e.T_map_lidar,
                         e.status == SweepStatus::kDegenerate ? std::optional<Eigen::Vector3d>(e.quality.weakest_direction)
                                                              : std::nullopt);
    }
    feed_fusion(batch);
    if (e.status != SweepStatus::kTimeNotIncreasing) e.T_map_lidar = fusion_->pose();
  }
  ++counts_.sweeps;
  switch (e.status) {
    case SweepStatus::kFirst:
    case SweepStatus::kRegistered: ++counts_.registered; break;
    case SweepStatus::kDegenerate: ++counts_.registered; ++counts_.degenerate; break;
    case SweepStatus::kTooFewPoints: ++counts_.too_few_points; break;
    case SweepStatus::kFailed: ++counts_.failed; break;
    case SweepStatus::kTimeNotIncreasing: ++counts_.time_not_increasing; break;
  }
  batch.nav.clear();
  batch.nav_ahead.clear();
  if (e.status != SweepStatus::kTimeNotIncreasing) {
    batch.nav = samples_of(batch, e);
    if (!batch.nav.empty()) last_sample_ns_ = batch.nav.back().stamp_ns;
  }
  batch.placement = SweepPlacement{.by = fusion_ ? PlacedBy::kFused : PlacedBy::kLidarOdometry,
                                   .registered = is_registered(e.status) || e.status == SweepStatus::kFirst,
                                   .degenerate = e.status == SweepStatus::kDegenerate,
                                   .status = static_cast<std::uint8_t>(e.status),
                                   .constraint = e.quality.constraint,
                                   .rms_residual_m = e.quality.rms_residual_m,
                                   .position_sigma_m = fusion_ ? fusion_->horizontal_sigma_m() : 0.0};
  return Placement{e.stamp_ns, e.T_map_lidar, e.status, e.quality};
}

}  // namespace terrascope::odometry
