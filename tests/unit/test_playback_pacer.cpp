// Playback transport with an injected clock: due times at each speed, pause and resume from the
// last batch shown, steps, run-until, re-anchoring after a slow stretch, and waits woken by
// the controls; the pace kept, worked out by hand from the batches shown and the clock.

#include <atomic>
#include <thread>

#include <gtest/gtest.h>

#include "core/pipeline/playback_pacer.hpp"

namespace terrascope {
namespace {

constexpr std::int64_t kMs = 1'000'000;

struct FakeClock {
  std::int64_t now = 1'000 * kMs;
  PlaybackPacer::Clock clock() {
    return [this] { return now; };
  }
};

TEST(PlaybackPacer, PausedUntilPlayThenPacedByLogTimeAtTheChosenSpeed) {
  FakeClock c;
  PlaybackPacer pacer(c.clock());
  EXPECT_FALSE(pacer.delay_ns(0).has_value());  // paused at the start
  pacer.play();
  EXPECT_EQ(pacer.delay_ns(5'000 * kMs), 0);  // the first batch starts the clock
  pacer.mark_shown(5'000 * kMs);
  EXPECT_EQ(pacer.delay_ns(5'100 * kMs), 100 * kMs);  // 0.1 s of log at 1×
  c.now += 40 * kMs;
  EXPECT_EQ(pacer.delay_ns(5'100 * kMs), 60 * kMs);
  pacer.set_speed(4.0);  // now is log time 5.04 s: the next 60 ms of log take 15 ms
  EXPECT_EQ(pacer.delay_ns(5'100 * kMs), 15 * kMs);
  pacer.set_speed(100.0);  // clamped to 8×
  EXPECT_DOUBLE_EQ(pacer.speed(), 8.0);
  pacer.set_speed(0.01);
  EXPECT_DOUBLE_EQ(pacer.speed(), 0.25);
  EXPECT_EQ(pacer.delay_ns(5'100 * kMs), 240 * kMs);
}

TEST(PlaybackPacer, ResumingAfterAPauseStartsFromTheLastBatchShown) {
  FakeClock c;
  PlaybackPacer pacer(c.clock());
  pacer.play();
  pacer.mark_shown(0);
  c.now += 100 * kMs;
  pacer.mark_shown(100 * kMs);
  pacer.pause();
  c.now += 60'000 * kMs;  // a minute's pause
  EXPECT_FALSE(pacer.delay_ns(200 * kMs).has_value());
  pacer.play();
  EXPECT_EQ(pacer.delay_ns(200 * kMs), 100 * kMs);  // not due at once: the pause does not count
}

TEST(PlaybackPacer, StepsShowOneBatchEachWhilePaused) {
  FakeClock c;
  PlaybackPacer pacer(c.clock());
  pacer.step();
  pacer.step();
  EXPECT_EQ(pacer.delay_ns(0), 0);
  pacer.mark_shown(0);
  EXPECT_EQ(pacer.delay_ns(100 * kMs), 0);
  pacer.mark_shown(100 * kMs);
  EXPECT_FALSE(pacer.delay_ns(200 * kMs).has_value());
}

TEST(PlaybackPacer, RunUntilShowsEverythingUpToTAtOnceThenPauses) {
  FakeClock c;
  PlaybackPacer pacer(c.clock());
  pacer.play();
  pacer.run_until(3'000 * kMs);
  EXPECT_FALSE(pacer.playing());
  for (std::int64_t t = 0; t <= 3'000 * kMs; t += 100 * kMs) {
    ASSERT_EQ(pacer.delay_ns(t), 0) << t;
    pacer.mark_shown(t);
  }
  EXPECT_FALSE(pacer.delay_ns(3'100 * kMs).has_value());
}

TEST(PlaybackPacer, ABatchLateByMoreThanTheLagReanchorsInsteadOfBursting) {
  FakeClock c;
  PlaybackPacer pacer(c.clock(), 250 * kMs);
  pacer.play();
  pacer.mark_shown(0);
  c.now += 1'000 * kMs;  // processing took 1 s for the next 0.1 s of log
  EXPECT_EQ(pacer.delay_ns(100 * kMs), 0);
  pacer.mark_shown(100 * kMs);
  EXPECT_EQ(pacer.delay_ns(200 * kMs), 100 * kMs);  // paced again from the late batch
  // A small lag keeps the anchor: the next batch catches up.
  c.now += 200 * kMs;  // 100 ms late
  pacer.mark_shown(200 * kMs);
  EXPECT_EQ(pacer.delay_ns(300 * kMs), 0);
}

// Shows a batch every `every_ms` of clock, each 100 ms of log after the last, `count` times.
void show_batches(FakeClock& c, PlaybackPacer& pacer, std::int64_t& stamp, std::int64_t every_ms, int count) {
  for (int i = 0; i < count; ++i) {
    c.now += every_ms * kMs;
    stamp += 100 * kMs;
    pacer.mark_shown(stamp);
  }
}

TEST(PlaybackPacer, ThePaceKeptIsLogTimeShownPerClockTime) {
  FakeClock c;
  PlaybackPacer pacer(c.clock());
  pacer.set_speed(8.0);
  pacer.play();
  std::int64_t stamp = 0;
  pacer.mark_shown(stamp);
  show_batches(c, pacer, stamp, 12, 40);  // 0.1 s of log every 12 ms: 8.33×, 0.48 s of clock
  EXPECT_FALSE(pacer.pace().has_value());  // not a second of playing yet
  show_batches(c, pacer, stamp, 25, 60);  // then every 25 ms: 4×
  // The window is 3 s, so it holds everything: 10 s of log over 0.48 + 1.5 s of clock.
  ASSERT_TRUE(pacer.pace().has_value());
  EXPECT_DOUBLE_EQ(pacer.pace()->asked, 8.0);
  EXPECT_NEAR(pacer.pace()->kept, 10.0 / 1.98, 1e-9);
  EXPECT_TRUE(pacer.pace()->behind());
  show_batches(c, pacer, stamp, 25, 120);  // 3 more seconds at 4×: the window sees only those
  EXPECT_NEAR(pacer.pace()->kept, 4.0, 1e-9);
  EXPECT_TRUE(pacer.pace()->behind());
}

TEST(PlaybackPacer, PlayingOnTimeKeepsThePaceAndAStallDoesNot) {
  FakeClock c;
  PlaybackPacer pacer(c.clock());
  pacer.play();
  std::int64_t stamp = 0;
  pacer.mark_shown(stamp);
  show_batches(c, pacer, stamp, 100, 20);  // on time at 1× for 2 s
  EXPECT_NEAR(pacer.pace()->kept, 1.0, 1e-9);
  EXPECT_FALSE(pacer.pace()->behind());
  c.now += 900 * kMs;  // waiting for the next batch, less than a second: still the batches' pace
  EXPECT_NEAR(pacer.pace()->kept, 1.0, 1e-9);
  c.now += 2'100 * kMs;  // nothing for 3 s: 2 s of log over 5 s of clock
  EXPECT_NEAR(pacer.pace()->kept, 0.4, 1e-9);
  EXPECT_TRUE(pacer.pace()->behind());
}

TEST(PlaybackPacer, ThePaceStartsOverOnPauseSpeedChangeAndRunAhead) {
  FakeClock c;
  PlaybackPacer pacer(c.clock());
  pacer.play();
  std::int64_t stamp = 0;
  pacer.mark_shown(stamp);
  show_batches(c, pacer, stamp, 200, 10);  // 0.5× for 2 s
  ASSERT_TRUE(pacer.pace().has_value());
  EXPECT_NEAR(pacer.pace()->kept, 0.5, 1e-9);
  pacer.set_speed(2.0);
  EXPECT_FALSE(pacer.pace().has_value());  // a new speed: measured afresh
  show_batches(c, pacer, stamp, 50, 21);  // on time at 2× for 1.05 s
  EXPECT_NEAR(pacer.pace()->kept, 2.0, 1e-9);
  pacer.pause();
  EXPECT_FALSE(pacer.pace().has_value());
  pacer.play();
  pacer.run_until(stamp + 10 * 100 * kMs);
  show_batches(c, pacer, stamp, 1, 10);  // run ahead: not playback
  EXPECT_FALSE(pacer.pace().has_value());
}

TEST(PlaybackPacer, AWaitIsWokenByStepAndEndedByStop) {
  PlaybackPacer pacer;  // the real clock: these waits end through the controls, not time
  std::atomic<int> shown{0};
  std::atomic<bool> last = true;
  std::thread viewer([&] {
    for (std::int64_t t = 0; t < 10 * 100 * kMs; t += 100 * kMs) {
      if (!pacer.wait_until_due(t)) {
        last = false;
        return;
      }
      ++shown;
    }
  });
  pacer.step();
  while (shown.load() < 1) std::this_thread::yield();
  pacer.step();
  while (shown.load() < 2) std::this_thread::yield();
  pacer.stop();
  viewer.join();
  EXPECT_EQ(shown.load(), 2);
  EXPECT_FALSE(last.load());
}

}  // namespace
}  // namespace terrascope
