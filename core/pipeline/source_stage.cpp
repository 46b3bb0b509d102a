#include "core/pipeline/source_stage.hpp"

#include <chrono>
#include <cstdint>

namespace terrascope {

void SourceStage::run(std::stop_token stop, BatchQueue& out, FirstError& error) {
  using Clock = std::chrono::steady_clock;
  const std::size_t count = max_batches_ > 0 ? max_batches_ : SIZE_MAX;
  try {
    for (std::size_t i = 0; i < count && !stop.stop_requested(); ++i) {
      const auto t0 = Clock::now();
      std::optional<SensorBatch> batch = source_.next(i);
      if (!batch) break;  // the end of the log, or of the live stream
      ReadBatch item{std::move(*batch), 0.0};
      item.read_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      if (!out.push(std::move(item))) break;
    }
  } catch (...) {
    error.capture();
  }
  out.close();
}

}  // namespace terrascope
