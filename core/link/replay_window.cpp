#include "core/link/replay_window.hpp"

namespace terrascope {

CounterVerdict ReplayWindow::check(std::uint64_t counter) const {
  if (counter == 0 || counter > kMaxLinkCounter) return CounterVerdict::kTooFarAhead;  // 0 is never sent
  if (!started_) return CounterVerdict::kNew;
  if (counter > highest_) return counter - highest_ > kMaxCounterAdvance ? CounterVerdict::kTooFarAhead : CounterVerdict::kNew;
  const std::uint64_t back = highest_ - counter;
  if (back >= kWidth) return CounterVerdict::kTooOld;
  return (seen_ >> back) & 1U ? CounterVerdict::kRepeated : CounterVerdict::kNew;
}

void ReplayWindow::take(std::uint64_t counter) {
  if (!started_) {
    started_ = true;
    highest_ = counter;
    seen_ = 1;
    return;
  }
  if (counter > highest_) {
    const std::uint64_t shift = counter - highest_;
    seen_ = shift >= kWidth ? 0 : seen_ << shift;
    seen_ |= 1U;
    highest_ = counter;
    return;
  }
  seen_ |= std::uint64_t{1} << (highest_ - counter);
}

}  // namespace terrascope
