#include "core/pipeline/playback_pacer.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace terrascope {

std::int64_t PlaybackPacer::steady_now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

PlaybackPacer::PlaybackPacer(Clock clock, std::int64_t max_lag_ns) : clock_(std::move(clock)), max_lag_ns_(max_lag_ns) {}

void PlaybackPacer::play() {
  {
    const std::lock_guard lock(mutex_);
    playing_ = true;
    shown_.clear();
    // Playback resumes from the last batch shown, not from where the clock would have been.
    anchor_clock_ns_ = last_shown_ns_ ? std::optional(clock_()) : std::nullopt;
    anchor_stamp_ns_ = last_shown_ns_;
  }
  changed_.notify_all();
}

void PlaybackPacer::pause() {
  {
    const std::lock_guard lock(mutex_);
    playing_ = false;
    shown_.clear();
  }
  changed_.notify_all();
}

void PlaybackPacer::set_speed(double speed) {
  {
    const std::lock_guard lock(mutex_);
    if (!std::isfinite(speed)) speed = 1.0;
    speed = std::clamp(speed, 0.25, 8.0);
    // Keep the log time of now continuous across the change.
    if (playing_ && anchor_clock_ns_) {
      const std::int64_t now = clock_();
      const auto media = *anchor_stamp_ns_ + static_cast<std::int64_t>(static_cast<double>(now - *anchor_clock_ns_) * speed_);
      anchor_clock_ns_ = now;
      anchor_stamp_ns_ = media;
    }
    if (speed != speed_) shown_.clear();
    speed_ = speed;
  }
  changed_.notify_all();
}

void PlaybackPacer::step() {
  {
    const std::lock_guard lock(mutex_);
    ++steps_;
  }
  changed_.notify_all();
}

void PlaybackPacer::run_until(std::int64_t stamp_ns) {
  {
    const std::lock_guard lock(mutex_);
    playing_ = false;
    shown_.clear();
    run_until_ns_ = stamp_ns;
  }
  changed_.notify_all();
}

void PlaybackPacer::stop() {
  {
    const std::lock_guard lock(mutex_);
    stopped_ = true;
  }
  changed_.notify_all();
}

bool PlaybackPacer::playing() const {
  const std::lock_guard lock(mutex_);
  return playing_;
}

double PlaybackPacer::speed() const {
  const std::lock_guard lock(mutex_);
  return speed_;
}

bool PlaybackPacer::stopped() const {
  const std::lock_guard lock(mutex_);
  return stopped_;
}

std::optional<std::int64_t> PlaybackPacer::delay_ns(std::int64_t stamp_ns) const {
  const std::lock_guard lock(mutex_);
  return delay_locked(stamp_ns);
}

std::optional<std::int64_t> PlaybackPacer::delay_locked(std::int64_t stamp_ns) const {
  if (stamp_ns <= run_until_ns_ || steps_ > 0) return 0;
  if (!playing_) return std::nullopt;
  if (!anchor_clock_ns_) return 0;  // the first batch since play() starts the clock
  const double ahead_ns = static_cast<double>(stamp_ns - *anchor_stamp_ns_) / speed_;
  const auto due = *anchor_clock_ns_ + static_cast<std::int64_t>(ahead_ns);
  return std::max<std::int64_t>(0, due - clock_());
}

void PlaybackPacer::mark_shown(std::int64_t stamp_ns) {
  const std::lock_guard lock(mutex_);
  mark_shown_locked(stamp_ns);
}

void PlaybackPacer::mark_shown_locked(std::int64_t stamp_ns) {
  const std::int64_t now = clock_();
  if (stamp_ns > run_until_ns_ && steps_ > 0 && !playing_) --steps_;
  if (playing_ && stamp_ns > run_until_ns_) {
    shown_.push_back({now, stamp_ns});
    while (shown_.size() > 2 && shown_[1].clock_ns <= now - kPaceWindowNs) shown_.pop_front();
  }
  if (playing_) {
    bool re_anchor = !anchor_clock_ns_;
    if (!re_anchor) {
      const double ahead_ns = static_cast<double>(stamp_ns - *anchor_stamp_ns_) / speed_;
      const auto due = *anchor_clock_ns_ + static_cast<std::int64_t>(ahead_ns);
      re_anchor = now - due > max_lag_ns_;
    }
    if (re_anchor) {
      anchor_clock_ns_ = now;
      anchor_stamp_ns_ = stamp_ns;
    }
  }
  last_shown_ns_ = stamp_ns;
}

std::optional<PlaybackPace> PlaybackPacer::pace() const {
  const std::lock_guard lock(mutex_);
  if (!playing_ || shown_.empty()) return std::nullopt;
  const std::int64_t now = clock_();
  const Shown& first = shown_.front();
  const Shown& last = shown_.back();
  const std::int64_t end = now - last.clock_ns >= kPaceMinimumNs ? now : last.clock_ns;
  if (end - first.clock_ns < kPaceMinimumNs) return std::nullopt;
  return PlaybackPace{.asked = speed_,
                      .kept = static_cast<double>(last.stamp_ns - first.stamp_ns) / static_cast<double>(end - first.clock_ns)};
}

bool PlaybackPacer::wait_until_due(std::int64_t stamp_ns) {
  std::unique_lock lock(mutex_);
  for (;;) {
    if (stopped_) return false;
    const std::optional<std::int64_t> delay = delay_locked(stamp_ns);
    if (delay && *delay == 0) break;
    if (delay) {
      changed_.wait_for(lock, std::chrono::nanoseconds(*delay));
    } else {
      changed_.wait(lock);
    }
  }
  mark_shown_locked(stamp_ns);
  return true;
}

}  // namespace terrascope
