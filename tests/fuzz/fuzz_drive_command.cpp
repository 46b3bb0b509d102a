// Fuzz target: arbitrary bytes as a drive command at the robot's gate, keyed with the seeds'
// key and session on a fixed clock: every datagram gets exactly one verdict, counted once;
// whatever is accepted is for the gate's session and drives with finite values; a datagram
// re-encoded from an accepted one is authentic.
#include <cmath>
#include <cstdlib>
#include <span>
#include <string>

#include "core/link/drive_command.hpp"
#include "tests/fuzz/link_session_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace terrascope;
  const LinkMac mac = fuzz::operator_mac();
  const auto clock = [] { return fuzz::kNow; };
  CommandGate gate(mac, fuzz::kRobotEpoch, clock);
  const auto bytes = std::as_bytes(std::span(data, size));
  // The input, and each 80-byte piece of it, in turn (replays and orders come from repeats).
  std::size_t verdicts = 0;
  (void)gate.accept(bytes);
  ++verdicts;
  for (std::size_t at = 0; at + kDriveCommandBytes <= size; at += kDriveCommandBytes) {
    (void)gate.accept(bytes.subspan(at, kDriveCommandBytes));
    ++verdicts;
  }
  const auto& c = gate.counts();
  if (c.accepted + c.malformed + c.forged + c.other_session + c.replayed + c.out_of_order + c.too_far_ahead + c.stale !=
      verdicts) {
    std::abort();
  }
  if (const auto now = gate.current()) {
    if (!std::isfinite(now->linear_mps) || !std::isfinite(now->angular_radps)) std::abort();
    if (now->robot_epoch != fuzz::kRobotEpoch) std::abort();
    const auto again = encode_drive_command(*now, mac);
    CommandGate fresh(mac, fuzz::kRobotEpoch, clock);
    if (fresh.accept(again) != CommandVerdict::kAccepted) std::abort();
  }
  return 0;
}
