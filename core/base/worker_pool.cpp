#include "core/base/worker_pool.hpp"

#include <algorithm>
#include <exception>

namespace terrascope {

WorkerPool::WorkerPool(int threads) {
  if (threads <= 0) threads = static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this] { work(); });
}

WorkerPool::~WorkerPool() {
  {
    const std::lock_guard lock(mutex_);
    quit_ = true;
  }
  wake_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void WorkerPool::run_chunks(std::unique_lock<std::mutex>& lock) {
  // Takes chunks until none is left; `lock` is held on entry and on return.
  while (next_ < count_) {
    const std::size_t begin = next_;
    const std::size_t end = std::min(count_, begin + grain_);
    next_ = end;
    ++busy_;
    lock.unlock();
    std::exception_ptr error;
    try {
      (*body_)(begin, end);
    } catch (...) {
      error = std::current_exception();
    }
    lock.lock();
    if (error && !error_) error_ = error;
    --busy_;
  }
  if (busy_ == 0) done_.notify_all();
}

void WorkerPool::work() {
  std::unique_lock lock(mutex_);
  std::uint64_t seen = generation_;
  while (true) {
    wake_.wait(lock, [&] { return quit_ || generation_ != seen; });
    if (quit_) return;
    seen = generation_;
    run_chunks(lock);
  }
}

void WorkerPool::parallel_for(std::size_t count, std::size_t grain,
                              const std::function<void(std::size_t, std::size_t)>& body) {
  if (count == 0) return;
  std::unique_lock lock(mutex_);
  body_ = &body;
  count_ = count;
  grain_ = std::max<std::size_t>(grain, 1);
  next_ = 0;
  error_ = nullptr;
  ++generation_;
  wake_.notify_all();
  run_chunks(lock);
  done_.wait(lock, [&] { return next_ >= count_ && busy_ == 0; });
  body_ = nullptr;
  if (error_) {
    const std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
}

}  // namespace terrascope
