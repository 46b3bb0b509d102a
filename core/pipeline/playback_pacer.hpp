#pragma once
// Log playback's transport (docs/architecture.md §7): play, pause, speed 0.25×–8×, step one batch,
// and "run as fast as possible up to t" for scrubbing ahead of what has been processed. The
// pipeline's report thread asks wait_until_due() before handing a batch to the viewer; the UI
// thread calls the controls. Time comes from an injected clock, so the tests need no sleeps.
//
// Playback maps log time to the clock through an anchor (clock, log time) set when play
// starts, the speed changes or the first batch is shown. A batch that comes later than its
// due time by more than `max_lag_ns` (processing slower than the chosen speed) re-anchors on
// itself, so that a slow stretch is not followed by a burst.
//
// The pace playback keeps is measured from the batches shown while playing: log seconds per
// clock second over the last few seconds, so that the window can say when processing cannot
// keep the chosen speed.

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <limits>
#include <mutex>
#include <optional>

namespace terrascope {

// The speed asked for and the speed kept (log seconds per clock second).
struct PlaybackPace {
  static constexpr double kKeptFraction = 0.9;  // below 90 % of the asked speed: behind
  double asked = 1.0;
  double kept = 0.0;
  bool behind() const { return kept < kKeptFraction * asked; }
};

class PlaybackPacer {
 public:
  using Clock = std::function<std::int64_t()>;  // monotonic nanoseconds
  static constexpr std::int64_t kPaceWindowNs = 3'000'000'000;   // the pace is measured over this
  static constexpr std::int64_t kPaceMinimumNs = 1'000'000'000;  // and not before this much playing
  static std::int64_t steady_now_ns();

  explicit PlaybackPacer(Clock clock = &PlaybackPacer::steady_now_ns, std::int64_t max_lag_ns = 250'000'000);

  void play();
  void pause();
  void set_speed(double speed);  // clamped to [0.25, 8]
  void step();                   // shows one more batch while paused
  void run_until(std::int64_t stamp_ns);  // shows every batch stamped ≤ t at once, then pauses
  void stop();                   // every wait returns false from now on

  bool playing() const;
  double speed() const;
  bool stopped() const;

  // Clock nanoseconds until a batch stamped `stamp_ns` is due: 0 now, nothing while paused.
  std::optional<std::int64_t> delay_ns(std::int64_t stamp_ns) const;
  // Blocks (sleeping on a condition variable, woken by the controls) until the batch is due,
  // then records it as shown. Returns false when stopped.
  bool wait_until_due(std::int64_t stamp_ns);
  // Records a batch as shown without waiting (what wait_until_due does once it is due).
  void mark_shown(std::int64_t stamp_ns);

  // The pace of the batches shown while playing at the current speed, over the last
  // kPaceWindowNs of the clock: from the first batch shown in it to the last, or to now when
  // nothing was shown for kPaceMinimumNs (a stall counts). None while paused, stepping or
  // running ahead, and before kPaceMinimumNs of playing at this speed.
  std::optional<PlaybackPace> pace() const;

 private:
  struct Shown {
    std::int64_t clock_ns, stamp_ns;
  };
  std::optional<std::int64_t> delay_locked(std::int64_t stamp_ns) const;
  void mark_shown_locked(std::int64_t stamp_ns);

  Clock clock_;
  std::int64_t max_lag_ns_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  bool playing_ = false;
  bool stopped_ = false;
  double speed_ = 1.0;
  std::size_t steps_ = 0;
  std::int64_t run_until_ns_ = std::numeric_limits<std::int64_t>::min();
  std::optional<std::int64_t> anchor_clock_ns_, anchor_stamp_ns_;
  std::optional<std::int64_t> last_shown_ns_;
  std::deque<Shown> shown_;  // batches shown while playing at speed_, oldest first
};

}  // namespace terrascope
