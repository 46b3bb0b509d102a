#include "core/link/link_faults.hpp"

#include <string>

#include "core/base/error.hpp"

namespace terrascope {

LinkFaults::LinkFaults(LinkFaultConfig config) : config_(config), rng_(config.seed) {
  auto check = [](double p, double max, const char* what) {
    if (!(p >= 0.0 && p <= max)) {
      throw ConfigError(std::string("link faults: ") + what + " " + std::to_string(p) + " is not within [0, " +
                        std::to_string(max) + "]");
    }
  };
  check(config_.loss, 0.3, "loss");
  check(config_.reorder, 1.0, "reorder");
  check(config_.duplicate, 1.0, "duplicate");
  if (config_.delay_ns < 0 || config_.outage_ns < 0) throw ConfigError("link faults: a negative delay or outage");
}

std::vector<std::vector<std::byte>> LinkFaults::offer(std::span<const std::byte> datagram, std::int64_t t_ns) {
  ++counts_.offered;
  std::vector<std::vector<std::byte>> out;
  if (in_outage(t_ns)) {
    ++counts_.in_outage;
    held_.reset();
    return out;
  }
  if (config_.loss > 0.0 && uniform_(rng_) < config_.loss) {
    ++counts_.lost;
    return out;
  }
  std::vector<std::byte> d(datagram.begin(), datagram.end());
  if (!held_ && config_.reorder > 0.0 && uniform_(rng_) < config_.reorder) {
    held_ = std::move(d);
    ++counts_.reordered;
    return out;
  }
  const bool twice = config_.duplicate > 0.0 && uniform_(rng_) < config_.duplicate;
  out.push_back(d);
  if (twice) {
    out.push_back(std::move(d));
    ++counts_.duplicated;
  }
  if (held_) {
    out.push_back(std::move(*held_));
    held_.reset();
  }
  counts_.sent += out.size();
  return out;
}

}  // namespace terrascope
