#include "core/pose.hpp"

#include <algorithm>
#include <cmath>

namespace terrascope {

Eigen::Matrix3d attitude_from_oxts(double roll_rad, double pitch_rad, double yaw_rad) {
  return (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d oxts_from_attitude(const Eigen::Matrix3d& R) {
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {roll, pitch, yaw};
}

Eigen::Isometry3d pose_from_nav(const NavSample& nav, const LocalTangentPlane& world) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = attitude_from_oxts(nav.roll_rad, nav.pitch_rad, nav.yaw_rad);
  T.translation() = world.to_enu({nav.lat_deg, nav.lon_deg, nav.alt_m});
  return T;
}

NavSample nav_from_pose(std::int64_t stamp_ns, const Eigen::Isometry3d& T_world_imu, const LocalTangentPlane& world) {
  const Geodetic g = world.to_geodetic(T_world_imu.translation());
  const Eigen::Vector3d rpy = oxts_from_attitude(T_world_imu.linear());
  NavSample n;
  n.stamp_ns = stamp_ns;
  n.lat_deg = g.lat_deg;
  n.lon_deg = g.lon_deg;
  n.alt_m = g.alt_m;
  n.roll_rad = rpy.x();
  n.pitch_rad = rpy.y();
  n.yaw_rad = rpy.z();
  return n;
}

Eigen::Matrix3d attitude_on_ground(const Eigen::Vector3d& n, double heading_rad) {
  const Eigen::Vector2d fwd(std::cos(heading_rad), std::sin(heading_rad));
  const Eigen::Vector2d left(-fwd.y(), fwd.x());
  const double slope_fwd = -(n.x() * fwd.x() + n.y() * fwd.y()) / n.z();
  const double slope_left = -(n.x() * left.x() + n.y() * left.y()) / n.z();
  return attitude_from_oxts(std::atan(slope_left), -std::atan(slope_fwd), heading_rad);
}

bool Trajectory::append(std::int64_t stamp_ns, const Eigen::Isometry3d& T_world_imu) {
  if (!samples_.empty() && stamp_ns <= samples_.back().stamp_ns) return false;
  if (!T_world_imu.matrix().allFinite()) return false;
  samples_.push_back({stamp_ns, Eigen::Quaterniond(T_world_imu.linear()).normalized(), T_world_imu.translation(),
                      T_world_imu.translation()});
  while (samples_.size() > 2 && samples_.front().stamp_ns < stamp_ns - config_.keep_ns) {
    samples_.pop_front();
  }
  smooth_tail();
  return true;
}

void Trajectory::smooth_tail() {
  const std::int64_t w = config_.smoothing_half_window_ns;
  if (w <= 0) return;
  // The samples whose window the newest one entered: those within w of it.
  const std::int64_t newest = samples_.back().stamp_ns;
  std::size_t first = samples_.size() - 1;
  while (first > 0 && samples_[first - 1].stamp_ns >= newest - w) --first;
  for (std::size_t i = first; i < samples_.size(); ++i) {
    const std::int64_t ti = samples_[i].stamp_ns;
    std::size_t lo = i, hi = i;
    while (lo > 0 && samples_[lo - 1].stamp_ns >= ti - w) --lo;
    while (hi + 1 < samples_.size() && samples_[hi + 1].stamp_ns <= ti + w) ++hi;
    const std::size_t n = hi - lo + 1;
    if (n < static_cast<std::size_t>(std::max(config_.smoothing_min_samples, 2))) {
      samples_[i].t = samples_[i].t_raw;
      continue;
    }
    // Least squares x(τ) = a + b·τ with τ = t − t_i; the smoothed position is a.
    double st = 0, stt = 0;
    Eigen::Vector3d sx = Eigen::Vector3d::Zero(), stx = Eigen::Vector3d::Zero();
    for (std::size_t j = lo; j <= hi; ++j) {
      const double tau = static_cast<double>(samples_[j].stamp_ns - ti) * 1e-9;
      st += tau, stt += tau * tau;
      sx += samples_[j].t_raw;
      stx += tau * samples_[j].t_raw;
    }
    const double dn = static_cast<double>(n);
    const double det = dn * stt - st * st;
    samples_[i].t = det > 1e-12 ? ((stt * sx - st * stx) / det).eval() : (sx / dn).eval();
  }
}

Eigen::Isometry3d Trajectory::blend(const Sample& a, const Sample& b, double s) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = a.q.slerp(s, b.q).toRotationMatrix();
  T.translation() = a.t + s * (b.t - a.t);
  return T;
}

std::optional<Eigen::Isometry3d> Trajectory::pose_at(std::int64_t stamp_ns) const {
  if (samples_.empty()) return std::nullopt;
  const Sample& first = samples_.front();
  const Sample& last = samples_.back();
  if (stamp_ns < first.stamp_ns - config_.max_extrapolation_ns ||
      stamp_ns > last.stamp_ns + config_.max_extrapolation_ns) {
    return std::nullopt;
  }
  if (samples_.size() == 1) return blend(first, first, 0.0);

  // The segment [a, b] that contains stamp_ns, or the first/last one for extrapolation.
  auto it = std::upper_bound(samples_.begin(), samples_.end(), stamp_ns,
                             [](std::int64_t t, const Sample& s) { return t < s.stamp_ns; });
  if (it == samples_.begin()) ++it;
  if (it == samples_.end()) --it;
  const Sample& a = *(it - 1);
  const Sample& b = *it;
  if (stamp_ns > a.stamp_ns && stamp_ns < b.stamp_ns && b.stamp_ns - a.stamp_ns > config_.max_interpolation_gap_ns) {
    return std::nullopt;
  }
  const double s = static_cast<double>(stamp_ns - a.stamp_ns) / static_cast<double>(b.stamp_ns - a.stamp_ns);
  return blend(a, b, s);
}

}  // namespace terrascope
