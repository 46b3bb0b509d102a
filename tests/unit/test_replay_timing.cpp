// A capture replayed at its recorded timing: due times at each speed worked out by hand, and a
// stamp that jumps (one record stamped 2038, a clock step back) taken as following at once.

#include <cstdint>
#include <limits>

#include <gtest/gtest.h>

#include "core/logs/replay_timing.hpp"

namespace terrascope {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t k2011 = 1'316'995'200LL * 1'000'000'000LL;  // 2011-09-26, as KITTI

TEST(ReplayTiming, PacketsAreDueAtTheirCaptureTimeOverTheSpeed) {
  ReplayTiming at1(1.0), at2(2.0);
  for (ReplayTiming* t : {&at1, &at2}) EXPECT_EQ(t->due_ns(k2011), 0);
  EXPECT_EQ(at1.due_ns(k2011 + 100 * kMs), 100 * kMs);
  EXPECT_EQ(at2.due_ns(k2011 + 100 * kMs), 50 * kMs);
  EXPECT_EQ(at1.due_ns(k2011 + 1'900 * kMs), 1'900 * kMs);  // a 1.8 s gap is a gap, not a jump
  EXPECT_EQ(at1.due_ns(k2011 + 1'850 * kMs), 1'850 * kMs);  // slightly back: due at once, kept
  EXPECT_EQ(at1.jumps(), 0U);
}

TEST(ReplayTiming, AStampThatJumpsIsTakenAsFollowingTheOneBefore) {
  ReplayTiming t(1.0);
  t.due_ns(k2011);
  EXPECT_EQ(t.due_ns(k2011 + 100 * kMs), 100 * kMs);
  const std::int64_t y2038 = 2'147'483'647LL * 1'000'000'000LL;
  EXPECT_EQ(t.due_ns(y2038), 100 * kMs);  // not 27 years later
  EXPECT_EQ(t.jumps(), 1U);
  EXPECT_EQ(t.last_jump_ns(), y2038 - (k2011 + 100 * kMs));
  EXPECT_EQ(t.due_ns(k2011 + 200 * kMs), 100 * kMs);  // back again: a second jump, still no burst
  EXPECT_EQ(t.jumps(), 2U);
  EXPECT_LT(t.last_jump_ns(), 0);
  EXPECT_EQ(t.due_ns(k2011 + 300 * kMs), 200 * kMs);  // and the timing goes on from there
  EXPECT_EQ(t.due_ns(std::numeric_limits<std::int64_t>::min()), 200 * kMs);  // any stamp at all
  EXPECT_EQ(t.due_ns(std::numeric_limits<std::int64_t>::max()), 200 * kMs);
  EXPECT_EQ(t.jumps(), 4U);
}

}  // namespace
}  // namespace terrascope
