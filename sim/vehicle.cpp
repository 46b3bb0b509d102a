#include "sim/vehicle.hpp"

#include <algorithm>
#include <cmath>

#include "core/geometry/pose.hpp"

namespace terrascope::sim {
namespace {

constexpr std::int64_t kStepNs = 1'000'000;  // 1 kHz
constexpr std::int64_t kHistoryNs = 1'500'000'000;

double approach(double current, double target, double max_delta) {
  return current + std::clamp(target - current, -max_delta, max_delta);
}

}  // namespace

Vehicle::Vehicle(const WorldConfig& world, Route route, VehicleConfig config, std::int64_t start_ns)
    : world_(world), route_(std::move(route)), config_(config) {
  const RoutePose p = route_.at(0.0);
  state_ = {start_ns, p.xy_m.x(), p.xy_m.y(), p.heading_rad, config_.route_speed_mps, 0.0, 0.0};
  history_.push_back(state_);
}

void Vehicle::command(const DriveCommand& c) { command_ = c; }

void Vehicle::park() {
  command_ = DriveCommand{};
  state_.v = 0.0;
  state_.w = 0.0;
  history_.back() = state_;
}

void Vehicle::step(double dt) {
  if (!command_) {
    // On the route the pose is a function of arc length: exact, no drift.
    state_.v = approach(state_.v, config_.route_speed_mps, config_.max_accel_mps2 * dt);
    state_.s += state_.v * dt;
    const RoutePose p = route_.at(state_.s);
    state_.x = p.xy_m.x();
    state_.y = p.xy_m.y();
    state_.heading = p.heading_rad;
    state_.w = state_.v * p.curvature_per_m;
  } else {
    const double v_target = std::clamp(command_->linear_mps, -config_.max_speed_mps, config_.max_speed_mps);
    const double w_target = std::clamp(command_->angular_radps, -config_.max_yaw_rate_radps, config_.max_yaw_rate_radps);
    state_.v = approach(state_.v, v_target, config_.max_accel_mps2 * dt);
    state_.w = approach(state_.w, w_target, config_.max_yaw_accel_radps2 * dt);
    state_.heading += state_.w * dt;
    state_.x += state_.v * std::cos(state_.heading) * dt;
    state_.y += state_.v * std::sin(state_.heading) * dt;
  }
  // Stay inside the world (a commanded vehicle stops at its edge).
  const double h = world_.half_size_m - 5.0;
  if (std::abs(state_.x) > h || std::abs(state_.y) > h) {
    state_.x = std::clamp(state_.x, -h, h);
    state_.y = std::clamp(state_.y, -h, h);
    state_.v = 0.0;
  }
}

void Vehicle::advance_to(std::int64_t t_ns) {
  // Integrate past t, so that every time up to t interpolates between two states.
  while (state_.t_ns < t_ns) {
    step(static_cast<double>(kStepNs) * 1e-9);
    state_.t_ns += kStepNs;
    history_.push_back(state_);
  }
  while (history_.size() > 2 && history_.front().t_ns < state_.t_ns - kHistoryNs) history_.pop_front();
}

Eigen::Isometry3d Vehicle::T_world_imu(std::int64_t t_ns) const {
  // The two states around t (clamped to the history), interpolated.
  auto it = std::lower_bound(history_.begin(), history_.end(), t_ns,
                             [](const State& s, std::int64_t t) { return s.t_ns < t; });
  if (it == history_.end()) --it;
  const State& b = *it;
  const State& a = it == history_.begin() ? b : *(it - 1);
  const double u = b.t_ns == a.t_ns ? 0.0 : std::clamp(static_cast<double>(t_ns - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns), 0.0, 1.0);
  const double x = a.x + u * (b.x - a.x);
  const double y = a.y + u * (b.y - a.y);
  const double dh = std::remainder(b.heading - a.heading, 2 * 3.14159265358979323846);
  const double heading = a.heading + u * dh;

  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = attitude_on_ground(terrain_normal(world_, x, y), heading);
  T.translation() = Eigen::Vector3d(x, y, terrain_height_m(world_, x, y) + config_.imu_height_m);
  return T;
}

}  // namespace terrascope::sim
