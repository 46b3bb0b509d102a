// The queue between pipeline threads: order, the two overflow policies, close(), waits. No assert
// depends on how long anything takes: threads meet through latches and joins.

#include <chrono>
#include <cstdint>
#include <latch>
#include <optional>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "core/base/bounded_queue.hpp"

namespace terrascope {
namespace {

TEST(BoundedQueue, PopsInPushOrder) {
  BoundedQueue<int> q(8);
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(q.push(i));
  EXPECT_EQ(q.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(q.pop(), i);
  EXPECT_EQ(q.try_pop(), std::nullopt);
  EXPECT_EQ(q.high_water(), 5u);
  EXPECT_EQ(q.dropped(), 0u);
}

TEST(BoundedQueue, DropOldestKeepsTheNewestAndCountsEachDrop) {
  BoundedQueue<int> q(3, OverflowPolicy::kDropOldest);
  for (int i = 0; i < 10; ++i) EXPECT_TRUE(q.push(i));  // never blocks
  EXPECT_EQ(q.size(), 3u);
  EXPECT_EQ(q.dropped(), 7u);
  EXPECT_EQ(q.high_water(), 3u);
  EXPECT_EQ(q.pop(), 7);
  EXPECT_EQ(q.pop(), 8);
  EXPECT_TRUE(q.push(10));  // there was room: nothing more dropped
  EXPECT_EQ(q.dropped(), 7u);
  EXPECT_EQ(q.pop(), 9);
  EXPECT_EQ(q.pop(), 10);
}

TEST(BoundedQueue, BlockingProducerLosesNothingToASlowConsumer) {
  constexpr int kItems = 10'000;
  constexpr std::size_t kCapacity = 4;
  BoundedQueue<std::int64_t> q(kCapacity, OverflowPolicy::kBlock);
  std::int64_t sum = 0;
  int received = 0;
  bool in_order = true;
  std::thread consumer([&] {
    std::int64_t expected = 0;
    while (const auto item = q.pop()) {
      in_order = in_order && *item == expected++;
      sum += *item;
      ++received;
      // Slower than the producer, so the queue fills and push() has to wait.
      if (received % 64 == 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });
  for (std::int64_t i = 0; i < kItems; ++i) ASSERT_TRUE(q.push(i));
  q.close();
  consumer.join();
  EXPECT_EQ(received, kItems);
  EXPECT_TRUE(in_order);
  EXPECT_EQ(sum, std::int64_t{kItems} * (kItems - 1) / 2);
  EXPECT_EQ(q.dropped(), 0u);
  EXPECT_LE(q.high_water(), kCapacity);
}

TEST(BoundedQueue, CloseWakesABlockedPop) {
  BoundedQueue<std::string> q(2);
  std::latch started(1);
  std::optional<std::string> got = "unset";
  std::thread consumer([&] {
    started.count_down();
    got = q.pop();  // empty: waits until close()
  });
  started.wait();
  q.close();
  consumer.join();  // would hang if close() did not wake it
  EXPECT_EQ(got, std::nullopt);
}

TEST(BoundedQueue, CloseWakesABlockedPushAndPendingItemsStillDrain) {
  BoundedQueue<int> q(2, OverflowPolicy::kBlock);
  ASSERT_TRUE(q.push(1));
  ASSERT_TRUE(q.push(2));
  std::latch started(1);
  bool pushed = true;
  std::thread producer([&] {
    started.count_down();
    pushed = q.push(3);  // full: waits until close()
  });
  started.wait();
  q.close();
  producer.join();
  EXPECT_FALSE(pushed);
  EXPECT_FALSE(q.push(4));
  EXPECT_EQ(q.pop(), 1);
  EXPECT_EQ(q.pop(), 2);
  EXPECT_EQ(q.pop(), std::nullopt);
}

// waits() counts the pushes that found the queue full — what a stage stalled behind the next
// one; a push with room, and a dropping queue, never wait.
TEST(BoundedQueue, CountsThePushesThatWaitedForRoom) {
  BoundedQueue<int> q(2, OverflowPolicy::kBlock);
  ASSERT_TRUE(q.push(1));
  ASSERT_TRUE(q.push(2));
  EXPECT_EQ(q.waits(), 0u);
  std::thread producer([&] { EXPECT_TRUE(q.push(3)); });
  while (q.waits() == 0) std::this_thread::yield();  // the producer is in its wait
  EXPECT_EQ(q.pop(), 1);
  producer.join();
  EXPECT_EQ(q.waits(), 1u);
  EXPECT_EQ(q.pop(), 2);
  EXPECT_TRUE(q.push(4));  // room: no wait
  EXPECT_EQ(q.waits(), 1u);
  EXPECT_EQ(q.pop(), 3);
  EXPECT_EQ(q.pop(), 4);

  BoundedQueue<int> dropping(1, OverflowPolicy::kDropOldest);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(dropping.push(i));
  EXPECT_EQ(dropping.waits(), 0u);
  EXPECT_EQ(dropping.dropped(), 2u);
}

}  // namespace
}  // namespace terrascope
