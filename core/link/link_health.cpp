#include "core/link/link_health.hpp"

namespace terrascope {

void RateMeter::add(std::int64_t now_ns, std::size_t count) {
  const std::int64_t slot = now_ns / kBucketNs;
  const auto n = static_cast<std::int64_t>(counts_.size());
  const auto i = static_cast<std::size_t>(((slot % n) + n) % n);
  if (bucket_[i] != slot) {
    bucket_[i] = slot;
    counts_[i] = 0;
  }
  counts_[i] += count;
}

double RateMeter::per_second(std::int64_t now_ns) const {
  const std::int64_t slot = now_ns / kBucketNs;
  std::size_t total = 0;
  for (std::size_t i = 0; i < counts_.size(); ++i) {
    if (bucket_[i] >= slot - 10 && bucket_[i] < slot) total += counts_[i];  // the last 10 whole slots
  }
  return static_cast<double>(total);
}

}  // namespace terrascope
