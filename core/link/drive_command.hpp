#pragma once
// The command channel's datagram (docs/command-channel.md): a drive command (linear and angular
// velocity, emergency stop) with a sequence number, a timestamp and an HMAC-SHA256 over a
// pre-shared key. The robot side keeps a CommandGate: it accepts only authentic, fresh,
// in-order commands, counts every refusal by its reason, and says when the vehicle must stop —
// an emergency stop, or no valid command for the dead-man time (500 ms). Time comes from an
// injected clock.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <vector>

namespace terrascope {

inline constexpr std::size_t kDriveCommandBytes = 64;

struct DriveCommand {
  std::uint64_t sequence = 0;  // strictly increasing per sender
  std::int64_t stamp_ns = 0;   // the sender's clock (Unix epoch, ns)
  float linear_mps = 0.0F;     // forward speed
  float angular_radps = 0.0F;  // yaw rate, counter-clockwise positive
  bool emergency_stop = false;
};

// 32 random bytes from OpenSSL's generator, for a new robot.
std::vector<std::uint8_t> make_command_key();
// The key file holds the raw key bytes. Reading throws IoError (naming the file) when it cannot
// be read and ConfigError when it is empty; writing creates it readable by its owner only.
std::vector<std::uint8_t> read_command_key(const std::filesystem::path& path);
void write_command_key(const std::filesystem::path& path, std::span<const std::uint8_t> key);

// Throws ConfigError when the key is empty.
std::array<std::byte, kDriveCommandBytes> encode_drive_command(const DriveCommand& command,
                                                               std::span<const std::uint8_t> key);

enum class CommandVerdict : std::uint8_t { kAccepted, kMalformed, kForged, kReplayed, kOutOfOrder, kStale };

struct CommandGateConfig {
  std::int64_t max_age_ns = 250'000'000;    // older (or this far in the future) is stale
  std::int64_t dead_man_ns = 500'000'000;   // no valid command for this long: stop
};

struct CommandGateCounts {
  std::size_t accepted = 0, malformed = 0, forged = 0, replayed = 0, out_of_order = 0, stale = 0;
};

class CommandGate {
 public:
  using Clock = std::function<std::int64_t()>;
  // Throws ConfigError when the key is empty.
  CommandGate(std::vector<std::uint8_t> key, Clock clock, CommandGateConfig config = {});

  CommandVerdict accept(std::span<const std::byte> datagram);
  // The command to drive by now: nothing (stop) before the first valid command, after an
  // emergency stop, or once the dead-man time has passed since the last valid one.
  std::optional<DriveCommand> current() const;
  const CommandGateCounts& counts() const { return counts_; }
  bool emergency_stopped() const { return last_ && last_->emergency_stop; }

 private:
  std::vector<std::uint8_t> key_;
  Clock clock_;
  CommandGateConfig config_;
  CommandGateCounts counts_;
  std::optional<DriveCommand> last_;
  std::int64_t last_valid_at_ns_ = 0;
};

}  // namespace terrascope
