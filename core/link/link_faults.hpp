#pragma once
// Faults a link can have, injected on the robot's sending side (terrascope-sim serve, replay)
// to test the operator's end: datagrams lost, reordered or duplicated at set probabilities, a
// fixed delay, and an outage — nothing at all gets through for a while. Seeded: a run repeats.

#include <cstdint>
#include <optional>
#include <random>
#include <span>
#include <vector>

namespace terrascope {

struct LinkFaultConfig {
  double loss = 0.0;       // probability that a datagram is dropped, 0–0.3
  double reorder = 0.0;    // probability that one is held back and sent after the next
  double duplicate = 0.0;  // probability that one is sent twice
  std::int64_t delay_ns = 0;  // every datagram and frame leaves this much later
  std::int64_t outage_start_ns = -1;  // stream time (since the start) of an outage; -1: none
  std::int64_t outage_ns = 0;         // and how long it lasts
  std::uint64_t seed = 1;

  bool any() const { return loss > 0 || reorder > 0 || duplicate > 0 || delay_ns > 0 || outage_ns > 0; }
};

struct LinkFaultCounts {
  std::size_t offered = 0, sent = 0, lost = 0, reordered = 0, duplicated = 0, in_outage = 0;
};

class LinkFaults {
 public:
  explicit LinkFaults(LinkFaultConfig config);  // throws ConfigError on a probability outside [0, 0.3] (loss) or [0, 1]

  // What to send now for `datagram`, offered at stream time `t_ns`: nothing (lost, held back, in
  // an outage), it, it twice, or it and the one held back before it (reordered).
  std::vector<std::vector<std::byte>> offer(std::span<const std::byte> datagram, std::int64_t t_ns);
  bool in_outage(std::int64_t t_ns) const {
    return config_.outage_ns > 0 && t_ns >= config_.outage_start_ns && t_ns < config_.outage_start_ns + config_.outage_ns;
  }
  const LinkFaultCounts& counts() const { return counts_; }
  const LinkFaultConfig& config() const { return config_; }

 private:
  LinkFaultConfig config_;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
  std::optional<std::vector<std::byte>> held_;
  LinkFaultCounts counts_;
};

}  // namespace terrascope
