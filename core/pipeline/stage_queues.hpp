#pragma once
// What flows between the pipeline's stages (docs/architecture.md §8): the source hands read
// batches to the terrain stage; from there one kind of work item goes on through whichever of
// the texture and store stages the pipeline has, to the reports. A stage pops its input until
// that is closed (or the pipeline fails), and closes its output when it is done.

#include <atomic>
#include <exception>
#include <mutex>
#include <optional>
#include <vector>

#include "core/base/bounded_queue.hpp"
#include "core/pipeline/batch_report.hpp"
#include "core/sensors/sensor_batch.hpp"
#include "core/store/map_store.hpp"
#include "core/terrain/texture_job.hpp"

namespace terrascope {

struct ReadBatch {
  SensorBatch batch;
  double read_ms = 0.0;
};

// A batch after the terrain stage. Without a report it is the store's final flush (what
// changed since the last writes), which no report follows.
struct StageWork {
  std::optional<BatchReport> report;
  std::vector<TextureJob> jobs;     // for the texture stage
  std::optional<StoreBatch> store;  // for the store stage
};

using BatchQueue = BoundedQueue<ReadBatch>;
using WorkQueue = BoundedQueue<StageWork>;

// The state the stages share across threads, owned by the pipeline.
struct StageShared {
  std::atomic<std::int64_t> committed{-1};      // the last batch index the writer committed
  std::atomic<bool> failed{false};              // a stage failed: nothing waits for the writer any more
  std::atomic<std::size_t> texture_bytes_queued{0};  // texture copies handed to the writer, not yet written
};

// The first exception of any stage; later ones are consequences.
class FirstError {
 public:
  void capture() {
    const std::lock_guard lock(mutex_);
    if (!error_) error_ = std::current_exception();
  }
  void rethrow() const {
    if (error_) std::rethrow_exception(error_);
  }

 private:
  std::mutex mutex_;
  std::exception_ptr error_;
};

}  // namespace terrascope
