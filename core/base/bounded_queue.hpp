#pragma once
// The bounded queue that joins two pipeline threads (docs/architecture.md §8): playback blocks the
// producer while the queue is full (lossless back-pressure); live input never stalls the
// receiver: the oldest queued item is discarded and counted instead.

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>
#include <utility>

namespace terrascope {

enum class OverflowPolicy {
  kBlock,       // push() waits for room: nothing is lost (playback, logs)
  kDropOldest,  // push() discards the oldest item and counts it (live input)
};

template <typename T>
class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t capacity, OverflowPolicy policy = OverflowPolicy::kBlock)
      : capacity_(std::max<std::size_t>(capacity, 1)), policy_(policy) {}

  BoundedQueue(const BoundedQueue&) = delete;
  BoundedQueue& operator=(const BoundedQueue&) = delete;

  // Queues `item`. Under kBlock, waits while the queue is full. Returns false (and drops
  // `item`) once the queue is closed, including when close() ends the wait.
  bool push(T item) {
    std::unique_lock lock(mutex_);
    if (policy_ == OverflowPolicy::kBlock && !closed_ && items_.size() >= capacity_) {
      ++waits_;
      not_full_.wait(lock, [&] { return closed_ || items_.size() < capacity_; });
    }
    if (closed_) return false;
    if (items_.size() >= capacity_) {  // kDropOldest
      items_.pop_front();
      ++dropped_;
    }
    items_.push_back(std::move(item));
    high_water_ = std::max(high_water_, items_.size());
    lock.unlock();
    not_empty_.notify_one();
    return true;
  }

  // The oldest item; waits until there is one. nullopt once the queue is closed and drained.
  std::optional<T> pop() {
    std::unique_lock lock(mutex_);
    not_empty_.wait(lock, [&] { return closed_ || !items_.empty(); });
    return take(lock);
  }

  // The oldest item, waiting at most `timeout` for one; nullopt on timeout or once closed and drained.
  template <typename Rep, typename Period>
  std::optional<T> pop_for(std::chrono::duration<Rep, Period> timeout) {
    std::unique_lock lock(mutex_);
    not_empty_.wait_for(lock, timeout, [&] { return closed_ || !items_.empty(); });
    return take(lock);
  }

  // The oldest item if there is one, without waiting.
  std::optional<T> try_pop() {
    std::unique_lock lock(mutex_);
    return take(lock);
  }

  // Refuses further pushes and wakes every waiting thread; queued items can still be popped.
  void close() {
    {
      const std::lock_guard lock(mutex_);
      closed_ = true;
    }
    not_empty_.notify_all();
    not_full_.notify_all();
  }

  bool closed() const {
    const std::lock_guard lock(mutex_);
    return closed_;
  }
  std::size_t size() const {
    const std::lock_guard lock(mutex_);
    return items_.size();
  }
  std::size_t dropped() const {  // items discarded by kDropOldest
    const std::lock_guard lock(mutex_);
    return dropped_;
  }
  std::size_t waits() const {  // pushes that found the queue full and waited (kBlock)
    const std::lock_guard lock(mutex_);
    return waits_;
  }
  std::size_t high_water() const {  // the largest size() seen
    const std::lock_guard lock(mutex_);
    return high_water_;
  }
  std::size_t capacity() const { return capacity_; }
  OverflowPolicy policy() const { return policy_; }

 private:
  std::optional<T> take(std::unique_lock<std::mutex>& lock) {
    if (items_.empty()) return std::nullopt;
    std::optional<T> item(std::move(items_.front()));
    items_.pop_front();
    lock.unlock();
    not_full_.notify_one();
    return item;
  }

  const std::size_t capacity_;
  const OverflowPolicy policy_;
  mutable std::mutex mutex_;
  std::condition_variable not_empty_;
  std::condition_variable not_full_;
  std::deque<T> items_;
  bool closed_ = false;
  std::size_t dropped_ = 0;
  std::size_t waits_ = 0;
  std::size_t high_water_ = 0;
};

}  // namespace terrascope
