// Fuzz target: arbitrary bytes as a drive command at the robot's gate, keyed with the seeds'
// key on a fixed clock: every datagram gets exactly one verdict, counted once; whatever is
// accepted drives with finite values; a datagram re-encoded from an accepted one is authentic.
#include <cmath>
#include <cstdlib>
#include <span>

#include "core/link/drive_command.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::vector<std::uint8_t> key = {'f', 'u', 'z', 'z', '-', 'k', 'e', 'y'};
  constexpr std::int64_t kNow = 1'767'225'600'000'000'000;  // the seeds' stamp
  terrascope::CommandGate gate(key, [] { return kNow; });
  const auto bytes = std::as_bytes(std::span(data, size));
  // The input, and each 64-byte piece of it, in turn (replays and orders come from repeats).
  std::size_t verdicts = 0;
  (void)gate.accept(bytes);
  ++verdicts;
  for (std::size_t at = 0; at + terrascope::kDriveCommandBytes <= size; at += terrascope::kDriveCommandBytes) {
    (void)gate.accept(bytes.subspan(at, terrascope::kDriveCommandBytes));
    ++verdicts;
  }
  const auto& c = gate.counts();
  if (c.accepted + c.malformed + c.forged + c.replayed + c.out_of_order + c.stale != verdicts) std::abort();
  if (const auto now = gate.current()) {
    if (!std::isfinite(now->linear_mps) || !std::isfinite(now->angular_radps)) std::abort();
    const auto again = terrascope::encode_drive_command(*now, key);
    terrascope::CommandGate fresh(key, [] { return kNow; });
    if (fresh.accept(again) != terrascope::CommandVerdict::kAccepted) std::abort();
  }
  return 0;
}
