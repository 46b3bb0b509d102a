#pragma once
// The simulated vehicle: follows the route at a set speed, or follows drive commands
// (linear and angular velocity) within acceleration limits. Integrated at 1 kHz; poses in
// between are interpolated.

#include <cstdint>
#include <deque>
#include <optional>

#include <Eigen/Geometry>

#include "sim/route.hpp"
#include "sim/world_layout.hpp"

namespace terrascope::sim {

struct VehicleConfig {
  double route_speed_mps = 3.87;  // the paper's average speed
  double max_accel_mps2 = 1.5;
  double max_yaw_accel_radps2 = 2.0;
  double max_speed_mps = 8.0;
  double max_yaw_rate_radps = 1.2;
  double imu_height_m = 0.6;  // IMU above the ground under the vehicle
};

struct DriveCommand {
  double linear_mps = 0.0;
  double angular_radps = 0.0;
};

class Vehicle {
 public:
  Vehicle(const WorldConfig& world, Route route, VehicleConfig config, std::int64_t start_ns);

  // From now on follow these velocities (limited by the config) instead of the route.
  void command(const DriveCommand& c);
  void stop() { command({}); }  // brakes within the acceleration limits
  // Standing still from now on, at once (a vehicle that starts parked, awaiting commands).
  void park();
  bool following_route() const { return !command_; }

  // Integrates at least up to `t_ns` (never backwards).
  void advance_to(std::int64_t t_ns);
  // T_world_imu at a time within the last second of integration.
  Eigen::Isometry3d T_world_imu(std::int64_t t_ns) const;
  double speed_mps() const { return state_.v; }
  std::int64_t now_ns() const { return state_.t_ns; }

 private:
  struct State {
    std::int64_t t_ns;
    double x, y, heading, v, w, s;
  };
  void step(double dt_s);

  WorldConfig world_;
  Route route_;
  VehicleConfig config_;
  std::optional<DriveCommand> command_;
  State state_;
  std::deque<State> history_;
};

}  // namespace terrascope::sim
