#pragma once
// Which message counters of one sender's session a receiver has taken (docs/link-security.md):
// a counter is new when it is above the highest taken, or within the 64 below it and not taken
// yet (a link that reorders within 64 loses nothing); a counter taken before is a replay, one
// further back is too old to tell. A counter more than kMaxCounterAdvance beyond the highest
// taken, or beyond kMaxLinkCounter at all, is refused as well: one authentic message with a
// counter near 2^64 must not lock the sender's later messages out.

#include <cstdint>

namespace terrascope {

inline constexpr std::uint64_t kMaxLinkCounter = std::uint64_t{1} << 62;
inline constexpr std::uint64_t kMaxCounterAdvance = std::uint64_t{1} << 24;  // 2.6 h of HDL-32E packets lost

enum class CounterVerdict : std::uint8_t { kNew, kRepeated, kTooOld, kTooFarAhead };

class ReplayWindow {
 public:
  static constexpr std::uint64_t kWidth = 64;

  // What taking `counter` would be; nothing changes.
  CounterVerdict check(std::uint64_t counter) const;
  // Takes a counter check() called new, once its message is verified.
  void take(std::uint64_t counter);
  // A new session of the sender: nothing taken.
  void reset() { *this = ReplayWindow(); }
  std::uint64_t highest() const { return highest_; }

 private:
  bool started_ = false;
  std::uint64_t highest_ = 0;
  std::uint64_t seen_ = 0;  // bit k: highest_ − k taken
};

}  // namespace terrascope
