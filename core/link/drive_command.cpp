#include "core/link/drive_command.hpp"

#include <cmath>
#include <cstring>

#include "core/base/wire_bytes.hpp"
#include "core/link/datagram_seal.hpp"
#include "core/link/replay_window.hpp"

namespace terrascope {
namespace {

constexpr std::array<std::uint8_t, 4> kMagic = {'T', 'S', 'D', 'C'};
constexpr std::uint8_t kVersion = 2;
constexpr std::size_t kBodyBytes = 32;  // before the seal
static_assert(kBodyBytes + kDatagramSealBytes == kDriveCommandBytes);

}  // namespace

std::string_view to_string(CommandVerdict v) {
  switch (v) {
    case CommandVerdict::kAccepted: return "accepted";
    case CommandVerdict::kMalformed: return "malformed";
    case CommandVerdict::kForged: return "forged";
    case CommandVerdict::kOtherSession: return "of another session";
    case CommandVerdict::kReplayed: return "replayed";
    case CommandVerdict::kOutOfOrder: return "out of order";
    case CommandVerdict::kTooFarAhead: return "sequence too far ahead";
    case CommandVerdict::kStale: return "stale";
  }
  return "?";
}

std::array<std::byte, kDriveCommandBytes> encode_drive_command(const DriveCommand& c, const LinkMac& mac) {
  std::array<std::byte, kBodyBytes> body{};
  std::memcpy(body.data(), kMagic.data(), kMagic.size());
  body[4] = std::byte{kVersion};
  body[5] = std::byte{c.emergency_stop ? std::uint8_t{1} : std::uint8_t{0}};
  wire::put(body.data() + 8, c.robot_epoch);
  wire::put(body.data() + 16, c.stamp_ns);
  wire::put(body.data() + 24, c.linear_mps);
  wire::put(body.data() + 28, c.angular_radps);
  const std::vector<std::byte> sealed = seal_datagram(mac, SealedStream::kCommand, c.operator_epoch, c.sequence, body);
  std::array<std::byte, kDriveCommandBytes> out{};
  std::memcpy(out.data(), sealed.data(), out.size());
  return out;
}

CommandGate::CommandGate(LinkMac mac, std::uint64_t robot_epoch, Clock clock, CommandGateConfig config)
    : mac_(std::move(mac)), robot_epoch_(robot_epoch), clock_(std::move(clock)), config_(config) {}

CommandVerdict CommandGate::refuse(CommandVerdict v) {
  switch (v) {
    case CommandVerdict::kMalformed: ++counts_.malformed; break;
    case CommandVerdict::kForged: ++counts_.forged; break;
    case CommandVerdict::kOtherSession: ++counts_.other_session; break;
    case CommandVerdict::kReplayed: ++counts_.replayed; break;
    case CommandVerdict::kOutOfOrder: ++counts_.out_of_order; break;
    case CommandVerdict::kTooFarAhead: ++counts_.too_far_ahead; break;
    case CommandVerdict::kStale: ++counts_.stale; break;
    case CommandVerdict::kAccepted: break;
  }
  return v;
}

CommandVerdict CommandGate::accept(std::span<const std::byte> d) {
  if (d.size() != kDriveCommandBytes || std::memcmp(d.data(), kMagic.data(), kMagic.size()) != 0 ||
      d[4] != std::byte{kVersion}) {
    return refuse(CommandVerdict::kMalformed);
  }
  const std::byte* seal = d.data() + kBodyBytes;
  const std::array<std::byte, 1> which = {static_cast<std::byte>(SealedStream::kCommand)};
  if (!mac_.verify({which, std::span<const std::byte>(seal, 16), d.first(kBodyBytes)},
                   std::span(seal + 16, kLinkTagBytes))) {
    return refuse(CommandVerdict::kForged);
  }
  DriveCommand c;
  c.emergency_stop = (std::to_integer<std::uint8_t>(d[5]) & 1U) != 0;
  c.robot_epoch = wire::get<std::uint64_t>(d.data() + 8);
  c.stamp_ns = wire::get<std::int64_t>(d.data() + 16);
  c.linear_mps = wire::get<float>(d.data() + 24);
  c.angular_radps = wire::get<float>(d.data() + 28);
  c.operator_epoch = wire::get<std::uint64_t>(seal);
  c.sequence = wire::get<std::uint64_t>(seal + 8);
  // Another session: captured before the robot restarted, or sent by an operator since replaced.
  if (c.robot_epoch != robot_epoch_ || (last_ && c.operator_epoch < last_->operator_epoch)) {
    return refuse(CommandVerdict::kOtherSession);
  }
  if (!std::isfinite(c.linear_mps) || !std::isfinite(c.angular_radps)) {  // authentic, but nothing to drive by
    return refuse(CommandVerdict::kMalformed);
  }
  // A newer session of the operator starts its sequence again.
  const std::uint64_t last = last_ && last_->operator_epoch == c.operator_epoch ? last_->sequence : 0;
  if (c.sequence == last) return refuse(CommandVerdict::kReplayed);
  if (c.sequence < last) return refuse(CommandVerdict::kOutOfOrder);
  if (c.sequence > kMaxLinkCounter || c.sequence - last > kMaxCounterAdvance) {
    return refuse(CommandVerdict::kTooFarAhead);
  }
  const std::int64_t now = clock_();
  if (!wire::stamp_in_range(c.stamp_ns) || c.stamp_ns - now > config_.max_age_ns || now - c.stamp_ns > config_.max_age_ns) {
    return refuse(CommandVerdict::kStale);
  }
  last_ = c;
  last_valid_at_ns_ = now;
  ++counts_.accepted;
  return CommandVerdict::kAccepted;
}

std::optional<DriveCommand> CommandGate::current() const {
  if (!last_ || last_->emergency_stop) return std::nullopt;
  if (clock_() - last_valid_at_ns_ >= config_.dead_man_ns) return std::nullopt;
  return last_;
}

}  // namespace terrascope
