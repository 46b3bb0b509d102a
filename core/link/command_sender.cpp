#include "core/link/command_sender.hpp"

#include "core/base/error.hpp"

namespace terrascope {

CommandSender::CommandSender(Endpoint robot, std::vector<std::uint8_t> key, std::chrono::milliseconds period,
                             std::function<std::int64_t()> clock)
    : robot_(std::move(robot)), key_(std::move(key)), period_(period), clock_(std::move(clock)) {
  if (key_.empty()) throw ConfigError("command sender: the pre-shared key is empty");
  if (!clock_) {
    clock_ = [] {
      return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count();
    };
  }
  // Sequence numbers go on from the clock, so a restarted operator station is not "replayed".
  sequence_ = static_cast<std::uint64_t>(clock_() / 1000);
  thread_ = std::thread([this] { run(); });
}

CommandSender::~CommandSender() {
  stop_.store(true);
  thread_.join();
}

void CommandSender::set(float linear_mps, float angular_radps) {
  const std::lock_guard lock(mutex_);
  linear_ = linear_mps;
  angular_ = angular_radps;
}

void CommandSender::set_emergency_stop(bool on) { estop_.store(on); }

DriveCommand CommandSender::last() const {
  const std::lock_guard lock(mutex_);
  return last_;
}

void CommandSender::run() {
  auto next = std::chrono::steady_clock::now();
  while (!stop_.load()) {
    DriveCommand c;
    {
      const std::lock_guard lock(mutex_);
      c.sequence = ++sequence_;
      c.stamp_ns = clock_();
      c.emergency_stop = estop_.load();
      c.linear_mps = c.emergency_stop ? 0.0F : linear_;
      c.angular_radps = c.emergency_stop ? 0.0F : angular_;
      last_ = c;
    }
    try {
      if (socket_.send_to(robot_, encode_drive_command(c, key_))) sent_.fetch_add(1);
    } catch (const IoError&) {
      // An unreachable robot: the next command tries again; the robot's dead man covers the gap.
    }
    next += period_;
    std::this_thread::sleep_until(next);
  }
}

}  // namespace terrascope
