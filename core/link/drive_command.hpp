#pragma once
// The command channel's datagram (docs/command-channel.md): a drive command (linear and angular
// velocity, emergency stop) for one session of one robot, sealed by the operator
// (datagram_seal.hpp: its epoch, a counter, the operator → robot tag). The robot side keeps a
// CommandGate: it accepts only authentic commands for its own session, from the operator's
// latest session, in order and fresh; it counts every refusal by its reason, and says when the
// vehicle must stop — an emergency stop, or no valid command for the dead-man time (500 ms).
// Time comes from an injected clock.

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string_view>

#include "core/link/link_mac.hpp"

namespace terrascope {

inline constexpr std::size_t kDriveCommandBytes = 80;

struct DriveCommand {
  std::uint64_t robot_epoch = 0;     // the robot's session the command is for (its handshake gave it)
  std::uint64_t operator_epoch = 0;  // the sender's session
  std::uint64_t sequence = 0;        // from 1 in each robot session, +1 per command
  std::int64_t stamp_ns = 0;         // the sender's clock (Unix epoch, ns)
  float linear_mps = 0.0F;           // forward speed
  float angular_radps = 0.0F;        // yaw rate, counter-clockwise positive
  bool emergency_stop = false;
};

// `mac` is the operator → robot direction of the robot's link key.
std::array<std::byte, kDriveCommandBytes> encode_drive_command(const DriveCommand& command, const LinkMac& mac);

enum class CommandVerdict : std::uint8_t {
  kAccepted,
  kMalformed,     // not 80 bytes, not the magic or version, or (authentic) a velocity that is not finite
  kForged,        // the tag does not verify: another key, another robot, the other direction, altered
  kOtherSession,  // authentic, for another session of the robot or from an older session of the operator
  kReplayed,      // the last accepted sequence again
  kOutOfOrder,    // a sequence below the last accepted
  kTooFarAhead,   // a sequence more than 2^24 beyond the last accepted (or beyond 2^62)
  kStale,         // stamped more than 250 ms away from the robot's clock
};
std::string_view to_string(CommandVerdict verdict);

struct CommandGateConfig {
  std::int64_t max_age_ns = 250'000'000;    // older (or this far in the future) is stale
  std::int64_t dead_man_ns = 500'000'000;   // no valid command for this long: stop
};

struct CommandGateCounts {
  std::size_t accepted = 0, malformed = 0, forged = 0, other_session = 0, replayed = 0, out_of_order = 0,
              too_far_ahead = 0, stale = 0;
};

class CommandGate {
 public:
  using Clock = std::function<std::int64_t()>;
  // `mac`: the operator → robot direction of the link key; `robot_epoch`: this robot's session.
  CommandGate(LinkMac mac, std::uint64_t robot_epoch, Clock clock, CommandGateConfig config = {});

  CommandVerdict accept(std::span<const std::byte> datagram);
  // The command to drive by now: nothing (stop) before the first valid command, after an
  // emergency stop, or once the dead-man time has passed since the last valid one.
  std::optional<DriveCommand> current() const;
  const CommandGateCounts& counts() const { return counts_; }
  bool emergency_stopped() const { return last_ && last_->emergency_stop; }
  std::uint64_t robot_epoch() const { return robot_epoch_; }

 private:
  CommandVerdict refuse(CommandVerdict verdict);

  LinkMac mac_;
  std::uint64_t robot_epoch_;
  Clock clock_;
  CommandGateConfig config_;
  CommandGateCounts counts_;
  std::optional<DriveCommand> last_;
  std::int64_t last_valid_at_ns_ = 0;
};

}  // namespace terrascope
