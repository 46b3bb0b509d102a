#include "core/geometry/pose.hpp"

#include <algorithm>
#include <cmath>
#include <Eigen/LU>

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
  const Eigen::Quaterniond q = Eigen::Quaterniond(T_world_imu.linear()).normalized();
  samples_.push_back({stamp_ns, q, q, T_world_imu.translation(), T_world_imu.translation()});
  while (samples_.size() > 2 && samples_.front().stamp_ns < stamp_ns - config_.keep_ns) {
    samples_.pop_front();
  }
  smooth_tail();
  return true;
}

namespace {

// The rotation vector (axis · angle, angle in [0, π]) of a unit quaternion, and back.
Eigen::Vector3d rotation_log(const Eigen::Quaterniond& q) {
  const double sign = q.w() < 0.0 ? -1.0 : 1.0;  // q and −q are the same rotation
  const Eigen::Vector3d v = sign * q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;
  return (2.0 * std::atan2(s, sign * q.w()) / s) * v;
}

Eigen::Quaterniond rotation_exp(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  if (angle < 1e-12) return Eigen::Quaterniond(1.0, 0.5 * r.x(), 0.5 * r.y(), 0.5 * r.z()).normalized();
  const Eigen::Vector3d v = (std::sin(0.5 * angle) / angle) * r;
  return {std::cos(0.5 * angle), v.x(), v.y(), v.z()};
}

}  // namespace

void Trajectory::add_to_fit(OpenFit& fit, const Sample& of, const Sample& term) const {
  // Least squares x(τ) = a + b·τ (+ c·τ²) with τ = t − t_i; the smoothed position is a. The
  // attitude the same way in the tangent space at the sample: r_j = log(q_i⁻¹ q_j), smoothed
  // q_i·exp(a); for the tilt only, r_j less its component about the vertical u = q_i⁻¹·ẑ (a
  // horizontal vector stays horizontal through the fit, so the heading stays as measured).
  const double tau = static_cast<double>(term.stamp_ns - of.stamp_ns) * 1e-9;
  const Eigen::Vector3d powers(1.0, tau, tau * tau);
  fit.normal += powers * powers.transpose();
  fit.rhs.leftCols<3>() += powers * term.t_raw.transpose();
  if (config_.attitude_smoothing != AttitudeSmoothing::kOff) {
    Eigen::Vector3d r = rotation_log(of.q_raw.conjugate() * term.q_raw);
    if (config_.attitude_smoothing == AttitudeSmoothing::kTilt) {
      const Eigen::Vector3d up = of.q_raw.conjugate() * Eigen::Vector3d::UnitZ();  // in the sample's frame
      r -= r.dot(up) * up;
    }
    fit.rhs.rightCols<3>() += powers * r.transpose();
  }
  ++fit.samples;
}

void Trajectory::solve_fit(const OpenFit& fit, Sample& s) const {
  s.t = s.t_raw;
  s.q = s.q_raw;
  if (fit.samples < std::max(config_.smoothing_min_samples, 2)) return;
  Eigen::Matrix<double, 1, 6> value;  // the polynomial's value at τ = 0
  if (config_.smoothing_order >= 2) {
    value = (fit.normal.inverse() * fit.rhs).row(0);
  } else {
    value = (fit.normal.topLeftCorner<2, 2>().inverse() * fit.rhs.topRows<2>()).row(0);
  }
  if (!value.allFinite()) return;
  s.t = value.head<3>().transpose();
  if (config_.attitude_smoothing != AttitudeSmoothing::kOff) s.q = (s.q_raw * rotation_exp(value.tail<3>().transpose())).normalized();
}

void Trajectory::smooth_tail() {
  const std::int64_t w = config_.smoothing_half_window_ns;
  if (w <= 0) return;
  const Sample& newest = samples_.back();
  while (open_.size() >= samples_.size()) open_.pop_front();  // (a keep_ns shorter than the window)
  // Windows the newest sample is past are final.
  while (!open_.empty() && samples_[samples_.size() - 1 - open_.size()].stamp_ns < newest.stamp_ns - w) {
    open_.pop_front();
  }
  // The newest sample joins every open window…
  const std::size_t first_open = samples_.size() - 1 - open_.size();
  for (std::size_t k = 0; k < open_.size(); ++k) {
    Sample& s = samples_[first_open + k];
    add_to_fit(open_[k], s, newest);
    solve_fit(open_[k], s);
  }
  // …and opens its own, with the samples within w before it.
  OpenFit& own = open_.emplace_back();
  std::size_t lo = samples_.size() - 1;
  while (lo > 0 && samples_[lo - 1].stamp_ns >= newest.stamp_ns - w) --lo;
  for (std::size_t j = lo; j < samples_.size(); ++j) add_to_fit(own, newest, samples_[j]);
  solve_fit(own, samples_.back());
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
