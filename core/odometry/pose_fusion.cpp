#include "core/odometry/pose_fusion.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "core/geometry/pose.hpp"

namespace terrascope::odometry {
namespace {

Eigen::Isometry3d interpolate(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b, double s) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(a.linear()).slerp(s, Eigen::Quaterniond(b.linear())).toRotationMatrix();
  T.translation() = (1.0 - s) * a.translation() + s * b.translation();
  return T;
}

// Rotation about the world's vertical by `yaw` about the point `c`.
Eigen::Isometry3d yaw_about(double yaw, const Eigen::Vector3d& c) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = c - T.linear() * c;
  return T;
}

}  // namespace

PoseFusion::PoseFusion(const FusionConfig& config, const Eigen::Isometry3d& T_imu_lidar, bool heading_known,
                       double anchor_sigma_m)
    : config_(config),
      T_imu_lidar_(T_imu_lidar),
      T_lidar_imu_(T_imu_lidar.inverse()),
      heading_known_(heading_known),
      anchor_sigma_m_(anchor_sigma_m),
      sigma_h_(anchor_sigma_m) {}

std::optional<Eigen::Isometry3d> PoseFusion::odometry_at(std::int64_t t) const {
  if (sweeps_.empty() || t > sweeps_.back().stamp_ns || t < sweeps_.front().stamp_ns) return std::nullopt;
  auto it = std::lower_bound(sweeps_.begin(), sweeps_.end(), t,
                             [](const Sweep& s, std::int64_t v) { return s.stamp_ns < v; });
  if (it->stamp_ns == t || it == sweeps_.begin()) return it->T_odom;
  const Sweep& b = *it;
  const Sweep& a = *std::prev(it);
  const double s = static_cast<double>(t - a.stamp_ns) / static_cast<double>(b.stamp_ns - a.stamp_ns);
  return interpolate(a.T_odom, b.T_odom, s);
}

void PoseFusion::add_node(const Sweep& s) {
  Node n;
  n.stamp_ns = s.stamp_ns;
  n.T_odom = s.T_odom;
  if (nodes_.empty()) {
    n.T_world = s.T_odom;  // the odometry starts at the anchor: its frame is the world's
    prior_T_ = n.T_world;
    // The anchor: its position as the first fix knows it, its heading only when it had one.
    Vector6d sigma;
    sigma << anchor_sigma_m_, anchor_sigma_m_, std::max(2.0, anchor_sigma_m_), 0.05, 0.05,
        heading_known_ ? config_.course_sigma_rad : std::numbers::pi;
    prior_information_ = sigma.cwiseInverse().cwiseAbs2().asDiagonal();
  } else {
    const Node& p = nodes_.back();
    n.T_world = p.T_world * p.T_odom.inverse() * s.T_odom;
  }
  nodes_.push_back(n);
  const std::size_t max_nodes = static_cast<std::size_t>(std::ceil(config_.window_s / config_.node_period_s)) + 1;
  while (nodes_.size() > max_nodes) pop_oldest();
}

void PoseFusion::add_sweep(std::int64_t stamp_ns, const Eigen::Isometry3d& T_odom_lidar,
                           const std::optional<Eigen::Vector3d>& weak_direction) {
  if (!sweeps_.empty() && stamp_ns <= sweeps_.back().stamp_ns) return;
  if (!T_odom_lidar.matrix().allFinite()) return;
  sweeps_.push_back(Sweep{stamp_ns, T_odom_lidar, weak_direction});
  const auto period = static_cast<std::int64_t>(config_.node_period_s * 1e9);
  if (nodes_.empty() || stamp_ns - nodes_.back().stamp_ns >= period) {
    // Degenerate sweeps since the last node widen the edge along their weak direction.
    double weak_sq = 0.0;
    Eigen::Vector3d weak = Eigen::Vector3d::UnitX();
    if (!nodes_.empty()) {
      for (const Sweep& s : sweeps_) {
        if (s.stamp_ns <= nodes_.back().stamp_ns || !s.weak) continue;
        weak_sq += config_.degenerate_sigma_m * config_.degenerate_sigma_m;
        weak = nodes_.back().T_odom.linear().transpose() * *s.weak;  // into the edge's frame
      }
    }
    add_node(sweeps_.back());
    nodes_.back().weak_sigma_sq = weak_sq;
    nodes_.back().weak = weak;
    node_added_ = true;
  }
  tie_pending();
}

bool PoseFusion::may_wait(std::int64_t stamp_ns, std::size_t waiting) const {
  // A measurement far ahead of the odometry would hold every later one behind it (and, as the
  // newest, make them all "not newer"): refused; and the queue is bounded.
  const auto ahead = static_cast<std::int64_t>(config_.max_ahead_s * 1e9);
  if (!sweeps_.empty() && stamp_ns > sweeps_.back().stamp_ns + ahead) return false;
  return waiting < kMaxWaiting;
}

void PoseFusion::add_fix(const GnssFix& fix) {
  ++counts_.fixes;
  const bool finite = fix.position_m.allFinite() && std::isfinite(fix.sigma_h_m) && std::isfinite(fix.sigma_v_m);
  if (!finite || (last_fix_ns_ && fix.stamp_ns <= *last_fix_ns_) || !may_wait(fix.stamp_ns, pending_fixes_.size())) {
    ++counts_.fixes_rejected;
    return;
  }
  last_fix_ns_ = fix.stamp_ns;
  pending_fixes_.push_back(fix);
  tie_pending();
}

void PoseFusion::add_attitude(const AttitudeMeasurement& a) {
  if (!a.R_world_imu.allFinite() || (last_attitude_ns_ && a.stamp_ns <= *last_attitude_ns_) ||
      !may_wait(a.stamp_ns, pending_attitudes_.size())) {
    return;
  }
  last_attitude_ns_ = a.stamp_ns;
  pending_attitudes_.push_back(a);
  tie_pending();
}

FixVerdict PoseFusion::judge(const GnssFix& fix, const Eigen::Isometry3d& T_node_lidar, std::size_t node) {
  const Eigen::Vector3d p = (nodes_[node].T_world * T_node_lidar * T_lidar_imu_).translation();
  const Eigen::Vector2d innovation = (p - fix.position_m).head<2>();
  const double sigma_fix = std::max(fix.sigma_h_m, config_.fix_sigma_floor_m);
  const double sigma = std::sqrt(sigma_fix * sigma_fix + sigma_h_ * sigma_h_);
  if (innovation.norm() <= config_.gate_sigmas * sigma) {
    rejected_in_a_row_ = 0;
    return FixVerdict::kAccepted;
  }
  if (++rejected_in_a_row_ < config_.resync_after) return FixVerdict::kGlitch;
  rejected_in_a_row_ = 0;
  return FixVerdict::kResynced;
}

void PoseFusion::tie_pending() {
  bool fix_tied = false;
  while (!pending_fixes_.empty() && !nodes_.empty()) {
    const GnssFix fix = pending_fixes_.front();
    if (fix.stamp_ns > sweeps_.back().stamp_ns) break;  // the odometry has not reached it
    pending_fixes_.pop_front();
    // The node at or before the fix (the first one when it is older than all).
    std::size_t node = 0;
    while (node + 1 < nodes_.size() && nodes_[node + 1].stamp_ns <= fix.stamp_ns) ++node;
    const auto T_odom_fix = odometry_at(fix.stamp_ns);
    if (!T_odom_fix) {
      ++counts_.fixes_rejected;  // older than the window's odometry
      continue;
    }
    const Eigen::Isometry3d T_node_lidar = nodes_[node].T_odom.inverse() * *T_odom_fix;
    const FixVerdict v = judge(fix, T_node_lidar, node);
    if (v == FixVerdict::kGlitch) {
      ++counts_.fixes_rejected;
      continue;
    }
    if (v == FixVerdict::kResynced) {
      // The truth moved: what the window held of the old fixes no longer holds.
      ++counts_.resyncs;
      fixes_.clear();
      Vector6d sigma;
      sigma << 50.0, 50.0, 50.0, 0.05, 0.05, 0.2;
      prior_information_ = sigma.cwiseInverse().cwiseAbs2().asDiagonal();
    }
    ++counts_.fixes_accepted;
    fixes_.push_back(TiedFix{fix, node, T_node_lidar});
    fix_tied = true;
  }
  while (!pending_attitudes_.empty() && !nodes_.empty()) {
    const AttitudeMeasurement a = pending_attitudes_.front();
    if (a.stamp_ns > sweeps_.back().stamp_ns) break;
    pending_attitudes_.pop_front();
    std::size_t node = 0;
    while (node + 1 < nodes_.size() && nodes_[node + 1].stamp_ns <= a.stamp_ns) ++node;
    const auto T_odom_a = odometry_at(a.stamp_ns);
    if (!T_odom_a) continue;
    // One attitude a node is plenty (an INS gives 100 a second): the first after it.
    if (!attitudes_.empty() && attitudes_.back().node == node) continue;
    ++counts_.attitudes;
    if (a.heading) heading_known_ = true;
    attitudes_.push_back(TiedAttitude{a, node, (nodes_[node].T_odom.inverse() * *T_odom_a).linear()});
  }
  if (fix_tied || node_added_) {
    node_added_ = false;
    align_heading();
    solve();
  }
}

void PoseFusion::align_heading() {
  // Without a heading, the fixes give it once they spread: the yaw that turns the odometry's
  // track onto theirs, about the first fix.
  if (heading_known_ || fixes_.size() < 2) return;
  const auto place = [&](const TiedFix& f) { return (nodes_[f.node].T_world * f.T_node_lidar * T_lidar_imu_).translation(); };
  const Eigen::Vector3d p0 = place(fixes_.front());
  const Eigen::Vector3d g0 = fixes_.front().fix.position_m;
  double spread = 0.0, sin_sum = 0.0, cos_sum = 0.0;
  for (const TiedFix& f : fixes_) {
    const Eigen::Vector2d a = (place(f) - p0).head<2>();
    const Eigen::Vector2d b = (f.fix.position_m - g0).head<2>();
    spread = std::max(spread, b.norm());
    sin_sum += a.x() * b.y() - a.y() * b.x();
    cos_sum += a.dot(b);
  }
  if (spread < 10.0) return;
  const double yaw = std::atan2(sin_sum, cos_sum);
  const Eigen::Isometry3d R = yaw_about(yaw, p0);
  for (Node& n : nodes_) n.T_world = R * n.T_world;
  prior_T_ = R * prior_T_;
  heading_known_ = true;
}

void PoseFusion::solve() {
  const std::size_t n = nodes_.size();
  if (n == 0) return;
  const Eigen::Index dim = static_cast<Eigen::Index>(6 * n);
  Eigen::MatrixXd H(dim, dim);
  Eigen::VectorXd b(dim);
  constexpr double kEps = 1e-6;
  // Adds residual r(δ_i, δ_j) (numeric Jacobians) with information `info` and IRLS weight w.
  const auto add_term = [&](const std::vector<std::size_t>& vars, const auto& residual, const Eigen::MatrixXd& info) {
    const Eigen::VectorXd r0 = residual(std::vector<Vector6d>(vars.size(), Vector6d::Zero()));
    Eigen::MatrixXd J(r0.size(), static_cast<Eigen::Index>(6 * vars.size()));
    for (std::size_t v = 0; v < vars.size(); ++v) {
      for (int k = 0; k < 6; ++k) {
        std::vector<Vector6d> d(vars.size(), Vector6d::Zero());
        d[v][k] = kEps;
        const Eigen::VectorXd rp = residual(d);
        d[v][k] = -kEps;
        const Eigen::VectorXd rm = residual(d);
        J.col(static_cast<Eigen::Index>(6 * v) + k) = (rp - rm) / (2 * kEps);
      }
    }
    const Eigen::MatrixXd JtW = J.transpose() * info;
    for (std::size_t a = 0; a < vars.size(); ++a) {
      const Eigen::Index ia = static_cast<Eigen::Index>(6 * vars[a]);
      b.segment<6>(ia) += JtW.middleRows<6>(static_cast<Eigen::Index>(6 * a)) * r0;
      for (std::size_t c = 0; c < vars.size(); ++c) {
        const Eigen::Index ic = static_cast<Eigen::Index>(6 * vars[c]);
        H.block<6, 6>(ia, ic) += JtW.middleRows<6>(static_cast<Eigen::Index>(6 * a)) *
                                 J.middleCols<6>(static_cast<Eigen::Index>(6 * c));
      }
    }
  };
  for (int iteration = 0; iteration < config_.iterations; ++iteration) {
    H.setZero();
    b.setZero();
    // The oldest node's prior.
    add_term({0}, [&](const std::vector<Vector6d>& d) -> Eigen::VectorXd {
      return log_se3(prior_T_.inverse() * nodes_[0].T_world * exp_se3(d[0]));
    }, prior_information_);
    // The odometry between consecutive nodes.
    for (std::size_t k = 1; k < n; ++k) {
      const Node& a = nodes_[k - 1];
      const Node& c = nodes_[k];
      const Eigen::Isometry3d Z = a.T_odom.inverse() * c.T_odom;
      const double dist = Z.translation().norm();
      const double st = config_.odometry_sigma_floor_m + config_.odometry_sigma_per_m * dist;
      const double sr = config_.odometry_rotation_sigma_floor_rad + config_.odometry_rotation_sigma_per_m * dist;
      Matrix6d cov = Matrix6d::Zero();
      cov.topLeftCorner<3, 3>() = st * st * Eigen::Matrix3d::Identity() + c.weak_sigma_sq * c.weak * c.weak.transpose();
      cov.bottomRightCorner<3, 3>() = sr * sr * Eigen::Matrix3d::Identity();
      const Eigen::MatrixXd info = cov.inverse();
      add_term({k - 1, k}, [&](const std::vector<Vector6d>& d) -> Eigen::VectorXd {
        return log_se3(Z.inverse() * (a.T_world * exp_se3(d[0])).inverse() * (c.T_world * exp_se3(d[1])));
      }, info);
    }
    // The fixes, under the Cauchy kernel (reweighted each iteration).
    for (const TiedFix& f : fixes_) {
      const Node& node = nodes_[f.node];
      const int rows = f.fix.altitude ? 3 : 2;
      const auto residual = [&](const std::vector<Vector6d>& d) -> Eigen::VectorXd {
        const Eigen::Vector3d p = (node.T_world * exp_se3(d[0]) * f.T_node_lidar * T_lidar_imu_).translation();
        return (p - f.fix.position_m).head(rows);
      };
      const double sh = std::max(f.fix.sigma_h_m, config_.fix_sigma_floor_m);
      const double sv = std::max(f.fix.sigma_v_m, config_.fix_sigma_floor_m);
      Eigen::VectorXd sig(rows);
      sig.head<2>().setConstant(sh);
      if (rows == 3) sig[2] = sv;
      const Eigen::VectorXd r0 = residual({Vector6d::Zero()});
      const double u2 = r0.cwiseQuotient(sig).squaredNorm() / (config_.cauchy_sigmas * config_.cauchy_sigmas);
      const double w = 1.0 / (1.0 + u2);
      const Eigen::MatrixXd info = (w * sig.cwiseInverse().cwiseAbs2()).asDiagonal();
      add_term({f.node}, residual, info);
    }
    // Attitudes: roll, pitch and heading (OXTS angles) against the measured ones, each only where
    // it was measured — so a course, which says nothing of the tilt, pulls on the heading alone.
    for (const TiedAttitude& t : attitudes_) {
      const Node& node = nodes_[t.node];
      const Eigen::Vector3d measured = oxts_from_attitude(t.a.R_world_imu);
      const auto residual = [&](const std::vector<Vector6d>& d) -> Eigen::VectorXd {
        const Eigen::Matrix3d R = (node.T_world * exp_se3(d[0])).linear() * t.R_node_lidar * T_lidar_imu_.linear();
        const Eigen::Vector3d e = oxts_from_attitude(R) - measured;
        Eigen::VectorXd r(3);
        for (int k = 0; k < 3; ++k) r[k] = std::remainder(e[k], 2.0 * std::numbers::pi);
        return r;
      };
      Eigen::Vector3d inv_var = Eigen::Vector3d::Zero();
      if (t.a.tilt) inv_var.head<2>().setConstant(1.0 / (t.a.sigma_tilt_rad * t.a.sigma_tilt_rad));
      if (t.a.heading) inv_var[2] = 1.0 / (t.a.sigma_heading_rad * t.a.sigma_heading_rad);
      add_term({t.node}, residual, Eigen::MatrixXd(inv_var.asDiagonal()));
    }
    H.diagonal().array() += 1e-9;
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
    const Eigen::VectorXd dx = ldlt.solve(-b);
    if (!dx.allFinite()) break;
    for (std::size_t k = 0; k < n; ++k) nodes_[k].T_world = nodes_[k].T_world * exp_se3(dx.segment<6>(static_cast<Eigen::Index>(6 * k)));
    if (iteration + 1 == config_.iterations || dx.norm() < 1e-6) {
      // The marginal covariances the window needs: the newest node's (its horizontal σ, in the
      // world frame) and the second oldest's (its prior once the oldest leaves).
      Eigen::MatrixXd unit = Eigen::MatrixXd::Zero(dim, 12);
      unit.block<6, 6>(dim - 6, 0).setIdentity();
      if (n >= 2) unit.block<6, 6>(6, 6).setIdentity();
      const Eigen::MatrixXd columns = ldlt.solve(unit);
      const Eigen::Matrix3d body = columns.block<3, 3>(dim - 6, 0);
      const Eigen::Matrix3d R = nodes_.back().T_world.linear();
      const Eigen::Matrix3d world = R * body * R.transpose();
      sigma_h_ = std::sqrt(std::max(0.0, world(0, 0) + world(1, 1)));
      second_covariance_ = n >= 2 ? std::optional<Matrix6d>(columns.block<6, 6>(6, 6)) : std::nullopt;
      break;
    }
  }
  ++counts_.solves;
}

void PoseFusion::pop_oldest() {
  // The node that becomes the oldest keeps what the window knew of it: its estimate, with its
  // marginal covariance as the prior.
  if (nodes_.size() < 2) return;
  if (second_covariance_) {
    const Matrix6d sym = 0.5 * (*second_covariance_ + second_covariance_->transpose()) + 1e-12 * Matrix6d::Identity();
    prior_information_ = sym.inverse();
  }
  prior_T_ = nodes_[1].T_world;
  nodes_.pop_front();
  second_covariance_.reset();
  std::erase_if(fixes_, [](const TiedFix& f) { return f.node == 0; });
  for (TiedFix& f : fixes_) --f.node;
  std::erase_if(attitudes_, [](const TiedAttitude& a) { return a.node == 0; });
  for (TiedAttitude& a : attitudes_) --a.node;
  // Keep the odometry from the oldest node on.
  while (sweeps_.size() > 1 && sweeps_[1].stamp_ns <= nodes_.front().stamp_ns) sweeps_.pop_front();
}

Eigen::Isometry3d PoseFusion::pose() const {
  if (nodes_.empty()) return sweeps_.empty() ? Eigen::Isometry3d::Identity() : sweeps_.back().T_odom;
  const Node& n = nodes_.back();
  return n.T_world * n.T_odom.inverse() * sweeps_.back().T_odom;
}

}  // namespace terrascope::odometry
