#pragma once
// A robot link datagram with its seal (docs/link-security.md): the message, then the sender's
// epoch (8 bytes), the message's counter in that epoch (8 bytes, from 1, one counter per stream)
// and the tag (32 bytes) of the sender's direction over the stream's number, the epoch, the
// counter and the message. A DatagramGate is the receiver's check of one stream: the tag, the
// sender's current epoch, and the counter not taken before.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "core/link/link_mac.hpp"
#include "core/link/replay_window.hpp"

namespace terrascope {

inline constexpr std::size_t kDatagramSealBytes = 8 + 8 + kLinkTagBytes;

// The streams a seal can be for: a message sealed for one does not open as another.
enum class SealedStream : std::uint8_t { kLidar = 1, kPosition = 2, kNav = 3, kCommand = 4 };

std::vector<std::byte> seal_datagram(const LinkMac& mac, SealedStream stream, std::uint64_t epoch,
                                     std::uint64_t counter, std::span<const std::byte> message);

enum class DatagramVerdict : std::uint8_t {
  kAccepted,
  kMalformed,     // shorter than a seal, or (the caller's) not the stream's message
  kForged,        // the tag does not verify: another key, another robot, another direction or stream, or altered
  kOtherSession,  // authentic, but of an epoch that is not the sender's current one
  kReplayed,      // authentic, its counter taken before (or too far back to tell)
  kTooFarAhead,   // authentic, its counter beyond what the sender can have reached
  kNoSession,     // the sender's epoch is not known yet
};
std::string_view to_string(DatagramVerdict verdict);

struct DatagramGateCounts {
  std::size_t accepted = 0, malformed = 0, forged = 0, other_session = 0, replayed = 0, too_far_ahead = 0,
              no_session = 0;
  std::size_t refused() const { return malformed + forged + other_session + replayed + too_far_ahead + no_session; }
  void count(DatagramVerdict verdict);
};

class DatagramGate {
 public:
  DatagramGate(LinkMac mac, SealedStream stream) : mac_(std::move(mac)), stream_(stream) {}
  // The sender's epoch, as its authenticated handshake gave it: a new one forgets the counters taken.
  void set_epoch(std::uint64_t epoch);
  // The message inside `datagram` when it is accepted (a view into `datagram`), else nothing;
  // `verdict` says which. Counts every verdict.
  std::optional<std::span<const std::byte>> open(std::span<const std::byte> datagram, DatagramVerdict& verdict);
  const DatagramGateCounts& counts() const { return counts_; }
  const std::string& robot() const { return mac_.robot(); }

 private:
  LinkMac mac_;
  SealedStream stream_;
  std::optional<std::uint64_t> epoch_;
  ReplayWindow window_;
  DatagramGateCounts counts_;
};

}  // namespace terrascope
