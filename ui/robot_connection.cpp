#include "ui/robot_connection.hpp"

#include <chrono>
#include <cstdio>

#include "core/base/timestamp.hpp"
#include "core/base/error.hpp"
#include "core/link/link_epoch.hpp"
#include "core/link/link_key.hpp"

namespace terrascope::ui {
namespace {

}  // namespace

RobotConnection::RobotConnection(const RobotConnectionOptions& options) : options_(options) {
  RobotLinkConfig link;
  link.robot_host = options.host;
  link.ports = options.ports;
  if (options.simulated) {
    sim::SimRobotConfig robot;
    robot.sim.duration_s = options.sim_seconds;
    robot.sim.camera_rate_hz = options.sim_camera_rate_hz;
    robot.sim.render_cameras = options.sim_camera_rate_hz > 0.0;
    robot.drive = sim::DriveMode::kCommands;
    robot.ports = options.ports;
    robot.link_key = make_link_key();  // in memory only: both ends are this process
    link.link_key = robot.link_key;
    robot_ = std::make_unique<sim::SimRobot>(robot);
    link.profile = robot_->profile();
    link.robot_host = "127.0.0.1";
    link.listen_host = "127.0.0.1";
  } else {
    if (!options.profile.empty()) link.profile = read_robot_profile(options.profile);
    std::filesystem::path key_file = options.key_file;
    if (key_file.empty() && link.profile) key_file = link.profile->key_file;
    if (!key_file.empty()) link.link_key = read_link_key(key_file);
    if (!options.state_file.empty()) {
      const LinkEpoch e = next_link_epoch(options.state_file, wall_clock_ns);
      link.operator_epoch = e.epoch;
      if (!e.warning.empty()) std::fprintf(stderr, "terrascope: %s\n", e.warning.c_str());
    }
  }
  if (link.operator_epoch == 0) link.operator_epoch = link_epoch_from_clock(wall_clock_ns);
  link_ = std::make_shared<RobotLink>(link);
  if (robot_) {
    robot_thread_ = std::thread([this] {
      // The embedded robot stops with its reason; the operator station goes on (the link shows it lost).
      try {
        robot_->run();
      } catch (const std::exception& e) {
        std::fprintf(stderr, "terrascope: the simulated robot stopped: %s\n", e.what());
      } catch (...) {
        std::fprintf(stderr, "terrascope: the simulated robot stopped: an exception of unknown type\n");
      }
    });
  }
  if (!link.link_key.empty()) {
    CommandSenderConfig c;
    c.robot = Endpoint{link.robot_host, options.ports.command};
    c.link_key = link.link_key;
    c.operator_epoch = link.operator_epoch;
    c.session = [weak = std::weak_ptr<RobotLink>(link_)]() -> std::optional<RobotSession> {
      const auto l = weak.lock();
      return l ? l->robot_session() : std::nullopt;
    };
    c.heartbeat_timeout_ns = kHeartbeatTimeoutNs;  // the window's timer beats; a frozen window stops the robot
    commands_ = std::make_unique<CommandSender>(std::move(c));
  }
}

RobotConnection::~RobotConnection() {
  commands_.reset();
  if (robot_) robot_->stop();
  if (robot_thread_.joinable()) robot_thread_.join();
  if (link_) link_->stop();
}

std::optional<sim::SimRobotStats> RobotConnection::robot_stats() const {
  if (!robot_) return std::nullopt;
  return robot_->stats();
}

std::string RobotConnection::description() const {
  if (options_.simulated) return "the simulated robot (loopback)";
  return options_.host;
}

}  // namespace terrascope::ui
