#pragma once
// The simulated robot on a real link (terrascope-sim serve; the GUI's embedded default): it
// drives the simulated world and sends what its sensors see to the operator exactly as a robot
// would (docs/robot-link.md) — Velodyne data and position packets and navigation datagrams on
// UDP, its profile and JPEG camera frames on the TCP stream it listens on — paced to their
// times, and it drives by the authenticated commands it receives (CommandGate: dead man,
// emergency stop). Everything it sends is signed with the link key (docs/link-security.md); its
// stream serves one operator at a time, the latest to complete the handshake. Faults can be
// injected into what it sends.

#include <atomic>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include "core/link/drive_command.hpp"
#include "core/link/link_faults.hpp"
#include "core/link/robot_profile.hpp"
#include "sim/sim_source.hpp"

namespace terrascope::sim {

enum class DriveMode : std::uint8_t {
  kRoute,     // follows the world's route (an autopilot); an emergency stop still halts it
  kCommands,  // stands until commanded, stops on the dead man
};

struct SimRobotConfig {
  SimConfig sim;  // the drive; its start time is set from the clock when run() starts
  DriveMode drive = DriveMode::kCommands;
  std::string operator_host = "127.0.0.1";  // where the UDP streams go
  std::string listen_host = "127.0.0.1";    // where the stream and the command port listen
  LinkPorts ports;
  std::string robot_name = "terrascope-sim";
  std::vector<std::uint8_t> link_key;  // the pre-shared link key (ConfigError when shorter than 16 bytes)
  // Where the robot keeps its epoch across restarts (link_epoch.hpp); empty: from the clock.
  std::filesystem::path state_file;
  LinkFaultConfig faults;
  // Drive time of a restart: the robot's software is down 1.5 s (nothing sent, the stream
  // closed; the vehicle drives on), then it comes back in a new session (a new epoch, its
  // counters from 1, the commands of the old session refused). -1: none.
  std::int64_t restart_at_ns = -1;
  int jpeg_quality = 90;
  std::function<std::int64_t()> clock;    // real-time clock (ns since the epoch); the system's by default
};

struct SimRobotStats {
  std::size_t batches = 0, packets = 0, position_packets = 0, nav_datagrams = 0, camera_frames = 0;
  std::size_t stream_clients = 0;   // operators that completed the handshake
  std::size_t stream_refused = 0;   // connections that did not (no key, wrong key, too slow, malformed)
  std::size_t restarts = 0;
  std::uint64_t epoch = 0;          // the robot's session now
  std::size_t thread_faults = 0;    // errors caught at the root of its server threads (they went on)
  LinkFaultCounts faults;  // of the LiDAR stream
  CommandGateCounts commands;
  std::size_t dead_man_stops = 0;
  double last_stop_delay_ms = 0.0;  // from the last valid command to the stop, at the last dead-man stop
  double late_ms_max = 0.0;         // how far behind its times the robot sent (simulation slower than real time)
  double speed_mps = 0.0;
};

class SimRobot {
 public:
  // Binds the command port and the stream's listener: IoError naming the port when one is taken.
  // ConfigError without a link key or with fault probabilities out of range.
  explicit SimRobot(SimRobotConfig config);
  ~SimRobot();
  SimRobot(const SimRobot&) = delete;
  SimRobot& operator=(const SimRobot&) = delete;

  void run();   // serves until the drive ends or stop()
  void stop();  // from any thread
  SimRobotStats stats() const;
  RobotProfile profile() const;  // as it sends it: no key file, no local path

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace terrascope::sim
