#pragma once
// When a replay sends each packet of a capture (terrascope-sim replay): its capture stamp after
// the first one's, divided by the speed. A stamp that jumps from the one before by more than
// `max_gap_ns` either way (a damaged record, a clock step, one record stamped 2038) is taken
// as following the one before at once and counted, so that one bad stamp can neither make the
// replay sleep for months nor send the rest in a burst.

#include <cstddef>
#include <cstdint>

namespace terrascope {

class ReplayTiming {
 public:
  static constexpr std::int64_t kDefaultMaxGapNs = 2'000'000'000;  // Velodyne sends every 0.55 ms, $GPRMC every 1 s

  explicit ReplayTiming(double speed, std::int64_t max_gap_ns = kDefaultMaxGapNs);

  // Nanoseconds after the replay's start at which the next packet, stamped `capture_ns`, is due.
  std::int64_t due_ns(std::int64_t capture_ns);

  std::size_t jumps() const { return jumps_; }              // stamps taken as following at once
  std::int64_t last_jump_ns() const { return last_jump_; }  // the size of the last jump (signed)

 private:
  double speed_;
  std::int64_t max_gap_ns_;
  bool started_ = false;
  std::int64_t last_capture_ns_ = 0;
  std::int64_t timeline_ns_ = 0;  // capture time since the first packet, jumps taken out
  std::size_t jumps_ = 0;
  std::int64_t last_jump_ = 0;
};

}  // namespace terrascope
