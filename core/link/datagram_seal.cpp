#include "core/link/datagram_seal.hpp"

#include <cstring>

#include "core/base/wire_bytes.hpp"

namespace terrascope {

std::vector<std::byte> seal_datagram(const LinkMac& mac, SealedStream stream, std::uint64_t epoch,
                                     std::uint64_t counter, std::span<const std::byte> message) {
  std::vector<std::byte> out(message.size() + kDatagramSealBytes);
  if (!message.empty()) std::memcpy(out.data(), message.data(), message.size());
  std::byte* seal = out.data() + message.size();
  wire::put(seal, epoch);
  wire::put(seal + 8, counter);
  const std::array<std::byte, 1> which = {static_cast<std::byte>(stream)};
  const LinkTag tag = mac.tag({which, std::span<const std::byte>(seal, 16), message});
  std::memcpy(seal + 16, tag.data(), tag.size());
  return out;
}

std::string_view to_string(DatagramVerdict v) {
  switch (v) {
    case DatagramVerdict::kAccepted: return "accepted";
    case DatagramVerdict::kMalformed: return "malformed";
    case DatagramVerdict::kForged: return "forged";
    case DatagramVerdict::kOtherSession: return "of another session";
    case DatagramVerdict::kReplayed: return "replayed";
    case DatagramVerdict::kTooFarAhead: return "counter too far ahead";
    case DatagramVerdict::kNoSession: return "before the session";
  }
  return "?";
}

void DatagramGateCounts::count(DatagramVerdict v) {
  switch (v) {
    case DatagramVerdict::kAccepted: ++accepted; break;
    case DatagramVerdict::kMalformed: ++malformed; break;
    case DatagramVerdict::kForged: ++forged; break;
    case DatagramVerdict::kOtherSession: ++other_session; break;
    case DatagramVerdict::kReplayed: ++replayed; break;
    case DatagramVerdict::kTooFarAhead: ++too_far_ahead; break;
    case DatagramVerdict::kNoSession: ++no_session; break;
  }
}

void DatagramGate::set_epoch(std::uint64_t epoch) {
  if (epoch_ == epoch) return;
  epoch_ = epoch;
  window_.reset();
}

std::optional<std::span<const std::byte>> DatagramGate::open(std::span<const std::byte> d, DatagramVerdict& verdict) {
  const auto decide = [&](DatagramVerdict v) {
    verdict = v;
    counts_.count(v);
  };
  if (d.size() < kDatagramSealBytes) {
    decide(DatagramVerdict::kMalformed);
    return std::nullopt;
  }
  const std::span<const std::byte> message = d.first(d.size() - kDatagramSealBytes);
  const std::byte* seal = d.data() + message.size();
  const std::array<std::byte, 1> which = {static_cast<std::byte>(stream_)};
  // The tag first: nothing unauthenticated moves the window or names a session.
  if (!mac_.verify({which, std::span<const std::byte>(seal, 16), message}, std::span(seal + 16, kLinkTagBytes))) {
    decide(DatagramVerdict::kForged);
    return std::nullopt;
  }
  const auto epoch = wire::get<std::uint64_t>(seal);
  const auto counter = wire::get<std::uint64_t>(seal + 8);
  if (!epoch_) {
    decide(DatagramVerdict::kNoSession);
    return std::nullopt;
  }
  if (epoch != *epoch_) {
    decide(DatagramVerdict::kOtherSession);
    return std::nullopt;
  }
  switch (window_.check(counter)) {
    case CounterVerdict::kNew: break;
    case CounterVerdict::kRepeated:
    case CounterVerdict::kTooOld: decide(DatagramVerdict::kReplayed); return std::nullopt;
    case CounterVerdict::kTooFarAhead: decide(DatagramVerdict::kTooFarAhead); return std::nullopt;
  }
  window_.take(counter);
  decide(DatagramVerdict::kAccepted);
  return message;
}

}  // namespace terrascope
