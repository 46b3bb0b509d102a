#include "core/pipeline/store_stage.hpp"

#include <chrono>

namespace terrascope {

void StoreStage::run(WorkQueue& in, WorkQueue& out) {
  using Clock = std::chrono::steady_clock;
  struct Done {
    WorkQueue& out;
    ~Done() { out.close(); }
  } done{out};
  while (auto work = in.pop()) {
    const std::size_t depth = in.size();
    const auto t0 = Clock::now();
    StoreBatch& batch = *work->store;
    const StoreWriteTimes parts = writer_.write(batch);
    std::size_t texture_bytes = 0;
    for (const StoreBatch::Texture& t : batch.textures) texture_bytes += t.texels->size() * sizeof(std::uint32_t);
    shared_.texture_bytes_queued -= texture_bytes;
    if (batch.is_batch) shared_.committed.store(batch.index);
    if (!work->report) continue;
    StoreBatchStats& stats = work->report->store;
    stats.durable = true;
    stats.write_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    stats.queue_depth = depth;
    stats.parts = parts;
    stats.voxels = batch.voxels.size();
    stats.node_colors = batch.node_colors.size();
    stats.textures = batch.textures.size();
    if (!out.push(StageWork{std::move(work->report), {}, std::nullopt})) return;
  }
}

}  // namespace terrascope
