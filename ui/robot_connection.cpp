#include "ui/robot_connection.hpp"

#include <cstdio>

#include "core/base/error.hpp"

namespace terrascope::ui {

RobotConnection::RobotConnection(const RobotConnectionOptions& options) : options_(options) {
  RobotLinkConfig link;
  link.robot_host = options.host;
  link.ports = options.ports;
  std::vector<std::uint8_t> key;
  if (options.simulated) {
    sim::SimRobotConfig robot;
    robot.sim.duration_s = options.sim_seconds;
    robot.sim.camera_rate_hz = options.sim_camera_rate_hz;
    robot.sim.render_cameras = options.sim_camera_rate_hz > 0.0;
    robot.drive = sim::DriveMode::kCommands;
    robot.ports = options.ports;
    robot.command_key = key = make_command_key();  // in memory only: both ends are this process
    robot_ = std::make_unique<sim::SimRobot>(robot);
    link.profile = robot_->profile();
    link.robot_host = "127.0.0.1";
    link.listen_host = "127.0.0.1";
  } else if (!options.profile.empty()) {
    link.profile = read_robot_profile(options.profile);
  }
  if (!options.simulated) {
    std::filesystem::path key_file = options.key_file;
    if (key_file.empty() && link.profile) key_file = link.profile->command_key_file;
    if (!key_file.empty()) key = read_command_key(key_file);
  }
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
  if (!key.empty()) commands_ = std::make_unique<CommandSender>(Endpoint{link.robot_host, options.ports.command}, key);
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
