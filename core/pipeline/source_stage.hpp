#pragma once
// The source stage: reads the source's batches in order into the terrain stage's queue until
// the source ends, `max_batches` are read or a stop is requested. A read error ends the stage
// (what was read still goes through the pipeline) and is the pipeline's error.

#include <cstddef>
#include <stop_token>

#include "core/pipeline/stage_queues.hpp"
#include "core/sensors/batch_source.hpp"

namespace terrascope {

class SourceStage {
 public:
  SourceStage(BatchSource& source, std::size_t max_batches) : source_(source), max_batches_(max_batches) {}
  void run(std::stop_token stop, BatchQueue& out, FirstError& error);

 private:
  BatchSource& source_;
  std::size_t max_batches_;  // 0: the whole source
};

}  // namespace terrascope
