#include "core/logs/replay_timing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace terrascope {

ReplayTiming::ReplayTiming(double speed, std::int64_t max_gap_ns)
    : speed_(std::isfinite(speed) && speed > 0.0 ? speed : 1.0), max_gap_ns_(std::max<std::int64_t>(0, max_gap_ns)) {}

std::int64_t ReplayTiming::due_ns(std::int64_t capture_ns) {
  if (!started_) {
    started_ = true;
    last_capture_ns_ = capture_ns;
    return 0;
  }
  // Stamps of any value: the difference in unsigned arithmetic, then read as signed, saturated.
  const auto wrapped = static_cast<std::uint64_t>(capture_ns) - static_cast<std::uint64_t>(last_capture_ns_);
  const bool forward = capture_ns >= last_capture_ns_;
  const std::uint64_t magnitude = forward ? wrapped : 0 - wrapped;
  last_capture_ns_ = capture_ns;
  if (magnitude > static_cast<std::uint64_t>(max_gap_ns_)) {
    ++jumps_;
    const auto size = static_cast<std::int64_t>(
        std::min<std::uint64_t>(magnitude, static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())));
    last_jump_ = forward ? size : -size;
    return static_cast<std::int64_t>(static_cast<double>(timeline_ns_) / speed_);
  }
  timeline_ns_ += forward ? static_cast<std::int64_t>(magnitude) : -static_cast<std::int64_t>(magnitude);
  return static_cast<std::int64_t>(static_cast<double>(std::max<std::int64_t>(0, timeline_ns_)) / speed_);
}

}  // namespace terrascope
