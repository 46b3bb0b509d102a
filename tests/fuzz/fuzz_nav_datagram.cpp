// Fuzz target: arbitrary bytes as a navigation datagram; what decodes must hold what the
// decoder promises (finite fields in range, σ ≥ 0), and go through the live assembler.
#include <cmath>
#include <cstdlib>
#include <span>

#include "core/link/live_batch_assembler.hpp"
#include "core/link/nav_datagram.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto bytes = std::as_bytes(std::span(data, size));
  terrascope::Diagnostics diag;
  if (const auto d = terrascope::decode_nav_datagram(bytes, diag, "fuzz")) {
    const auto& s = d->sample;
    if (!(std::abs(s.lat_deg) <= 90.0) || !(std::abs(s.lon_deg) <= 180.0) || !std::isfinite(s.alt_m)) std::abort();
    if (!std::isfinite(s.yaw_rad) || !std::isfinite(s.vel_up_mps) || !(s.pos_accuracy_m >= 0.0)) std::abort();
  } else if (diag.count(terrascope::WarningKind::kBadRecord) != 1) {
    std::abort();  // a refusal is always counted
  }
  terrascope::LiveBatchAssembler assembler;
  assembler.on_nav(bytes, 1'000'000'000);
  assembler.on_position(bytes, 1'000'000'001);
  assembler.on_lidar(bytes, 1'000'000'002);
  (void)assembler.poll(2'000'000'000);
  return 0;
}
