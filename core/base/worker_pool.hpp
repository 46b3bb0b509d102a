#pragma once
// A fixed set of worker threads for data-parallel loops (the CPU texture painter): started
// once, so a loop costs a wake-up, not a thread start. Not re-entrant: one loop at a time.

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace terrascope {

class WorkerPool {
 public:
  // threads ≤ 0: one per hardware thread. The calling thread works too, so `threads` − 1
  // workers are started.
  explicit WorkerPool(int threads = 0);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  // Calls body(begin, end) over [0, count) in chunks of `grain`, on all threads; returns when
  // every chunk is done. The first exception a chunk throws is rethrown here.
  void parallel_for(std::size_t count, std::size_t grain,
                    const std::function<void(std::size_t begin, std::size_t end)>& body);

 private:
  void work();
  void run_chunks(std::unique_lock<std::mutex>& lock);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void(std::size_t, std::size_t)>* body_ = nullptr;
  std::size_t count_ = 0;
  std::size_t grain_ = 1;
  std::size_t next_ = 0;
  std::size_t busy_ = 0;
  std::uint64_t generation_ = 0;
  std::exception_ptr error_;
  bool quit_ = false;
};

}  // namespace terrascope
