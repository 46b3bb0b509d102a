#pragma once
// A live session's link to its robot (docs/architecture.md §7): the RobotLink that receives, the
// CommandSender that drives (when there is a key), and — for the embedded default — the
// simulated robot itself, serving on loopback from its own thread. No Qt: the main window and
// the link panel hold it.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "core/link/command_sender.hpp"
#include "core/link/robot_link.hpp"
#include "sim/sim_robot.hpp"

namespace terrascope::ui {

struct RobotConnectionOptions {
  std::string host = "127.0.0.1";
  LinkPorts ports;
  std::filesystem::path profile;   // the robot's profile; empty: the one it sends
  std::filesystem::path key_file;  // the link key; empty: the profile's, if it names one
  // Where this station keeps its epoch across restarts (link_epoch.hpp); empty: from the clock.
  std::filesystem::path state_file;
  bool simulated = false;          // start the simulated robot on loopback (the embedded default)
  double sim_seconds = 3600.0;
  // The simulated robot's cameras (all three): rendering them is most of its work — 1.1× real
  // time at 2 Hz, 1.5× at 1 Hz on the 2-core development VM, before the pipeline and the view
  // take their share.
  double sim_camera_rate_hz = 1.0;
};

// Driving commands go only while the window's timer beats this recently (CommandSender): a
// frozen window sends none, and the robot's dead man stops it 500 ms after the last.
inline constexpr std::int64_t kHeartbeatTimeoutNs = 250'000'000;

class RobotConnection {
 public:
  // Throws Error (IoError when a port is taken, ConfigError for a bad profile or key).
  explicit RobotConnection(const RobotConnectionOptions& options);
  ~RobotConnection();
  RobotConnection(const RobotConnection&) = delete;
  RobotConnection& operator=(const RobotConnection&) = delete;

  const std::shared_ptr<RobotLink>& link() const { return link_; }
  CommandSender* commands() const { return commands_.get(); }  // null: no key, view only
  std::optional<sim::SimRobotStats> robot_stats() const;       // the simulated robot's own view
  const RobotConnectionOptions& options() const { return options_; }
  std::string description() const;

 private:
  RobotConnectionOptions options_;
  std::unique_ptr<sim::SimRobot> robot_;
  std::thread robot_thread_;
  std::shared_ptr<RobotLink> link_;
  std::unique_ptr<CommandSender> commands_;
};

}  // namespace terrascope::ui
