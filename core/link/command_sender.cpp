#include "core/base/timestamp.hpp"
#include "core/link/command_sender.hpp"

#include "core/base/error.hpp"
#include "core/link/link_key.hpp"

namespace terrascope {

CommandSender::CommandSender(CommandSenderConfig config) : config_(std::move(config)) {
  if (!config_.clock) config_.clock = wall_clock_ns;
  if (!config_.session) throw ConfigError("command sender: nothing gives the robot's session");
  if (config_.link_key.size() < kMinLinkKeyBytes) throw ConfigError("command sender: the link key is too short");
  last_heartbeat_ns_ = config_.clock();
  if (config_.period.count() > 0) thread_ = std::thread([this] { run(); });
}

CommandSender::~CommandSender() {
  stop_.store(true);
  if (thread_.joinable()) thread_.join();
}

void CommandSender::set(float linear_mps, float angular_radps) {
  const std::lock_guard lock(mutex_);
  linear_ = linear_mps;
  angular_ = angular_radps;
}

void CommandSender::set_emergency_stop(bool on) { estop_.store(on); }

void CommandSender::heartbeat() {
  const std::int64_t now = config_.clock();
  const std::lock_guard lock(mutex_);
  last_heartbeat_ns_ = now;
}

DriveCommand CommandSender::last() const {
  const std::lock_guard lock(mutex_);
  return last_;
}

CommandSenderCounts CommandSender::counts() const {
  const std::lock_guard lock(mutex_);
  return counts_;
}

std::optional<DriveCommand> CommandSender::tick() {
  const std::optional<RobotSession> robot = config_.session();
  const std::int64_t now = config_.clock();
  DriveCommand c;
  {
    const std::lock_guard lock(mutex_);
    if (!robot) {
      ++counts_.held_no_session;
      return std::nullopt;
    }
    c.emergency_stop = estop_.load();
    // A frozen UI cannot release the controls: nothing drives until it beats again. A stop still goes.
    if (!c.emergency_stop && config_.heartbeat_timeout_ns > 0 && now - last_heartbeat_ns_ > config_.heartbeat_timeout_ns) {
      ++counts_.held_ui_silent;
      return std::nullopt;
    }
    if (robot->name != session_.name || !mac_) mac_.emplace(std::span<const std::uint8_t>(config_.link_key), LinkDirection::kOperatorToRobot, robot->name);
    if (robot->name != session_.name || robot->epoch != session_.epoch) {  // a new session: its gate counts from 1
      session_ = *robot;
      sequence_ = 0;
    }
    c.robot_epoch = session_.epoch;
    c.operator_epoch = config_.operator_epoch;
    c.sequence = ++sequence_;
    c.stamp_ns = now;
    c.linear_mps = c.emergency_stop ? 0.0F : linear_;
    c.angular_radps = c.emergency_stop ? 0.0F : angular_;
    last_ = c;
  }
  std::array<std::byte, kDriveCommandBytes> datagram{};
  {
    const std::lock_guard lock(mutex_);
    datagram = encode_drive_command(c, *mac_);
  }
  try {
    if (socket_.send_to(config_.robot, datagram)) {
      const std::lock_guard lock(mutex_);
      ++counts_.sent;
    }
  } catch (const IoError&) {
    // An unreachable robot: the next command tries again; the robot's dead man covers the gap.
  }
  return c;
}

void CommandSender::run() {
  auto next = std::chrono::steady_clock::now();
  while (!stop_.load()) {
    tick();
    next += config_.period;
    std::this_thread::sleep_until(next);
  }
}

}  // namespace terrascope
