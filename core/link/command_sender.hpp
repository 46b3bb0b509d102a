#pragma once
// The operator's end of the command channel (docs/command-channel.md): sends the current drive
// command to the robot at 20 Hz — also when it is zero, since the stream is what keeps the
// robot moving — for the robot's current session (its handshake on the stream gave it; nothing
// is sent before), with the operator's epoch and a sequence from 1 in each robot session, sealed
// with the link key. The keyboard and on-screen controls only set what it sends.
//
// Failing safe: with a heartbeat timeout (the application's), driving commands go only while the
// UI thread beats: a frozen UI sends nothing, and the robot's dead man stops it. An emergency
// stop is sent whatever the UI does, until the robot's status says it is stopped, and on.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <vector>
#include <thread>

#include "core/link/drive_command.hpp"
#include "core/link/udp_socket.hpp"

namespace terrascope {

// Which robot, in which session: what its stream's handshake proved (RobotLink::robot_session).
struct RobotSession {
  std::string name;
  std::uint64_t epoch = 0;
};

struct CommandSenderConfig {
  Endpoint robot;  // its command port
  std::vector<std::uint8_t> link_key;
  std::uint64_t operator_epoch = 0;  // this station's session (link_epoch.hpp)
  std::function<std::optional<RobotSession>()> session;  // nothing: not known yet, nothing is sent
  std::chrono::milliseconds period{50};  // 0: no thread, the caller calls tick()
  std::function<std::int64_t()> clock;   // ns since the Unix epoch; the system's by default
  // Driving commands go only while heartbeat() came within this (0: no heartbeat needed).
  std::int64_t heartbeat_timeout_ns = 0;
};

struct CommandSenderCounts {
  std::size_t sent = 0;
  std::size_t held_no_session = 0;  // periods with nothing sent: the robot's session not known yet
  std::size_t held_ui_silent = 0;   // periods with nothing sent: no heartbeat from the UI
};

class CommandSender {
 public:
  explicit CommandSender(CommandSenderConfig config);
  ~CommandSender();
  CommandSender(const CommandSender&) = delete;
  CommandSender& operator=(const CommandSender&) = delete;

  void set(float linear_mps, float angular_radps);
  void set_emergency_stop(bool on);  // while on, every command carries the stop flag and zero velocity
  bool emergency_stop() const { return estop_.load(); }
  // From the UI thread, every tick of its timer: driving commands go while it beats.
  void heartbeat();

  // One period's work (the thread's, or a test's): the command sent, or nothing.
  std::optional<DriveCommand> tick();

  CommandSenderCounts counts() const;
  std::size_t sent() const { return counts().sent; }
  DriveCommand last() const;

 private:
  void run();

  CommandSenderConfig config_;
  UdpSocket socket_;
  mutable std::mutex mutex_;  // guards what follows
  float linear_ = 0.0F, angular_ = 0.0F;
  DriveCommand last_;
  std::optional<LinkMac> mac_;  // operator → robot, for the robot of session_
  RobotSession session_;        // the robot session the sequence counts in
  std::uint64_t sequence_ = 0;
  std::int64_t last_heartbeat_ns_ = 0;
  CommandSenderCounts counts_;
  std::atomic<bool> estop_{false};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace terrascope
