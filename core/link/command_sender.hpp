#pragma once
// The operator's end of the command channel (docs/command-channel.md): sends the current drive
// command to the robot at 20 Hz — also when it is zero, since the stream is what keeps the
// robot moving — with a fresh sequence number and stamp, signed with the pre-shared key. The
// keyboard and on-screen controls only set what it sends.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "core/link/drive_command.hpp"
#include "core/link/udp_socket.hpp"

namespace terrascope {

class CommandSender {
 public:
  // Starts sending to `robot` (its command port). ConfigError when the key is empty.
  CommandSender(Endpoint robot, std::vector<std::uint8_t> key, std::chrono::milliseconds period = std::chrono::milliseconds(50),
                std::function<std::int64_t()> clock = {});
  ~CommandSender();
  CommandSender(const CommandSender&) = delete;
  CommandSender& operator=(const CommandSender&) = delete;

  void set(float linear_mps, float angular_radps);
  void set_emergency_stop(bool on);  // while on, every command carries the stop flag and zero velocity
  bool emergency_stop() const { return estop_.load(); }
  std::size_t sent() const { return sent_.load(); }
  DriveCommand last() const;

 private:
  void run();

  Endpoint robot_;
  std::vector<std::uint8_t> key_;
  std::chrono::milliseconds period_;
  std::function<std::int64_t()> clock_;
  UdpSocket socket_;
  mutable std::mutex mutex_;
  float linear_ = 0.0F, angular_ = 0.0F;
  DriveCommand last_;
  std::uint64_t sequence_ = 0;
  std::atomic<bool> estop_{false};
  std::atomic<bool> stop_{false};
  std::atomic<std::size_t> sent_{0};
  std::thread thread_;
};

}  // namespace terrascope
