#include "core/pipeline/terrain_pipeline.hpp"

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <optional>
#include <thread>

#include "core/base/allocator_tuning.hpp"
#include "core/pipeline/source_stage.hpp"
#include "core/pipeline/store_stage.hpp"
#include "core/pipeline/terrain_stage.hpp"
#include "core/pipeline/texture_stage.hpp"
#include "core/store/map_grid.hpp"

namespace terrascope {
namespace {

TerrainConfig terrain_config(const PipelineConfig& config) {
  TerrainConfig terrain = config.terrain;
  terrain.texture_jobs = terrain.texture_jobs && static_cast<bool>(config.make_painter);
  if (config.store) terrain.keep_ground_voxels = false;  // the store keeps them; memory stays flat
  return terrain;
}

// Hands the reports to `on_batch` as they come, releasing free heap pages every
// `release_period_ns` of log time; an exception from `on_batch` fails the pipeline.
void consume_reports(WorkQueue& reports, const std::function<void(const BatchReport&)>& on_batch,
                     std::int64_t release_period_ns, PipelineTotals& totals, const std::function<void()>& fail) {
  std::optional<std::int64_t> released_at;
  while (auto work = reports.pop()) {
    if (!work->report) continue;
    const BatchReport& report = *work->report;
    ++totals.batches;
    if (release_period_ns > 0 && (!released_at || report.stamp_ns - *released_at >= release_period_ns)) {
      if (released_at) {
        release_free_heap();
        ++totals.heap_releases;
      }
      released_at = report.stamp_ns;
    }
    totals.batches_rejected += report.registration.rejected ? 1U : 0U;
    if (on_batch) {
      try {
        on_batch(report);
      } catch (...) {
        fail();
        reports.close();
      }
    }
  }
}

}  // namespace

TerrainPipeline::Opened TerrainPipeline::open_store(PipelineConfig config) {
  Opened opened{std::move(config), nullptr};
  PipelineConfig& c = opened.config;
  GridConfig grid = c.grid.value_or(GridConfig{});
  if (c.store) {
    const StoreConfig& sc = *c.store;
    opened.writer = std::make_unique<MapStore>(sc.path, MapOpen::kWrite, sc.write);
    MapStore& store = *opened.writer;
    // A map continues only with the grid it was made with, around the same anchor.
    if (const std::optional<GridConfig> stored = stored_grid(store)) {
      if (c.grid && !(*stored == *c.grid)) {
        char message[160];
        std::snprintf(message, sizeof message, ": the map was made with %.9g m voxels, not %.9g m", stored->voxel_size_m,
                      c.grid->voxel_size_m);
        throw StoreError(sc.path.string() + message);
      }
      grid = *stored;
    }
    store_grid(store, grid);
    if (c.make_painter) store.set_meta("textures", "on");
    if (const std::optional<Geodetic> anchor = store.anchor()) c.registration.anchor = anchor;
    store.begin_session(sc.source_name);
  }
  c.grid = grid;
  apply_grid(grid, c.registration);
  apply_grid(grid, c.terrain);
  return opened;
}

TerrainPipeline::TerrainPipeline(BatchSource& source, PipelineConfig config)
    : TerrainPipeline(source, open_store(std::move(config))) {}

TerrainPipeline::TerrainPipeline(BatchSource& source, Opened opened)
    : source_(source),
      config_(std::move(opened.config)),
      registration_(config_.registration),
      terrain_(terrain_config(config_)),
      writer_(std::move(opened.writer)) {
  if (writer_) {
    first_map_index_ = writer_->next_batch_index();
    anchor_stored_ = writer_->anchor().has_value();
    shared_.committed.store(first_map_index_ - 1);
  }
}

TerrainPipeline::~TerrainPipeline() = default;

PipelineTotals TerrainPipeline::run(const std::function<void(const BatchReport&)>& on_batch) {
  using Clock = std::chrono::steady_clock;
  const auto t_start = Clock::now();
  const bool texturing = static_cast<bool>(config_.make_painter);
  const bool storing = writer_ != nullptr;
  // The queues between the stages: a stage that is absent has no queue in front of it, and the
  // stage before it feeds the next one there is.
  const bool live = config_.mode == SourceMode::kLive;
  BatchQueue batches(live ? config_.live_queue_capacity : config_.queue_capacity,
                     live ? OverflowPolicy::kDropOldest : OverflowPolicy::kBlock);
  WorkQueue texture_in(config_.texture_queue_capacity);  // lossless: jobs are small
  WorkQueue store_in(storing ? config_.store->queue_capacity : 1);
  WorkQueue reports(64);  // small records; lossless
  WorkQueue& after_terrain = texturing ? texture_in : storing ? store_in : reports;
  WorkQueue& after_texture = storing ? store_in : reports;

  FirstError error;
  // A stage failed: keep its error, stop the source and unblock every queue.
  const std::function<void()> fail = [&] {
    error.capture();
    shared_.failed.store(true);
    stop_.request_stop();
    source_.interrupt();
    for (auto* q : {&texture_in, &store_in, &reports}) q->close();
    batches.close();
  };
  auto guarded = [&](auto&& body) {
    return [&, body] {
      try {
        body();
      } catch (...) {
        fail();
      }
    };
  };

  PagingConfig paging = storing ? config_.store->paging : PagingConfig{};
  paging.node_size_m = config_.grid->node_size_m();
  std::optional<std::filesystem::path> store_path;
  if (storing) store_path = config_.store->path;

  SourceStage source(source_, config_.max_batches);
  TerrainStage terrain(registration_, terrain_, diagnostics_, shared_,
                       {.deltas = config_.deltas, .texturing = texturing, .store_path = store_path, .paging = paging,
                        .first_map_index = first_map_index_, .anchor_stored = anchor_stored_});
  TextureStage texture(tdb_, shared_, {.make_painter = config_.make_painter, .store_path = store_path, .paging = paging});
  std::optional<StoreStage> store;
  if (storing) store.emplace(*writer_, shared_);

  std::vector<std::jthread> threads;
  threads.emplace_back([&] { source.run(stop_.get_token(), batches, error); });
  threads.emplace_back(guarded([&] { terrain.run(batches, after_terrain); }));
  if (texturing) threads.emplace_back(guarded([&] { texture.run(texture_in, after_texture); }));
  if (storing) threads.emplace_back(guarded([&] { store->run(store_in, reports); }));

  PipelineTotals totals;
  consume_reports(reports, on_batch, config_.release_period_ns, totals, fail);
  threads.clear();  // joins every stage
  // The stages' buffers, freed as they stopped, go back to the kernel now rather than at the
  // next period (a soak's last RSS sample, taken here, had ~110 MB of freed heap still resident).
  if (config_.release_period_ns > 0) release_free_heap();
  totals.texture_queue_high_water = texture_in.high_water();
  totals.store_queue_high_water = store_in.high_water();
  totals.store_queue_waits = store_in.waits();
  totals.painter = texturing ? texture.painter_name() : std::string();
  totals.batches_dropped = batches.dropped();
  totals.queue_high_water = batches.high_water();
  totals.wall_s = std::chrono::duration<double>(Clock::now() - t_start).count();
  error.rethrow();
  return totals;
}

}  // namespace terrascope
