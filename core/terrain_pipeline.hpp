#pragma once
// The threaded pipeline (ARCHITECTURE.md §8): a source thread reads batches, a second thread
// registers them (Eq. 1, Eq. 2), segments the new voxels and updates the PDB and MDB, and a
// third paints the nodes the cameras saw into the TDB (the texture stage, fed by the terrain
// stage's texture jobs). Stages are joined by bounded queues — lossless back-pressure for logs,
// drop-oldest (counted) for live input between the source and the terrain stage. Per-batch
// reports come back on the caller's thread, in order, once the batch's textures are painted.
// With a map file (PipelineConfig::store) a fourth thread writes each batch to the terrain
// store in one transaction (core/map_store.hpp), the terrain and texture stages page nodes in
// and out (core/terrain_pager.hpp), and a batch's report comes back once it is durable.

#include <atomic>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "core/batch_source.hpp"
#include "core/map_store.hpp"
#include "core/terrain_pager.hpp"
#include "core/registration.hpp"
#include "core/node_texture.hpp"
#include "core/terrain_builder.hpp"
#include "core/terrain_delta.hpp"
#include "core/texture_job.hpp"

namespace terrascope {

enum class SourceMode : std::uint8_t { kLog, kLive };

struct StoreConfig {
  std::filesystem::path path;  // created, or continued when it holds a map
  PagingConfig paging;
  std::int64_t texture_version_period_ns = 5'000'000'000;  // ≤ 1 texture version per node per period
  TextureCodec texture_codec = TextureCodec::kZstd;
  std::string source_name;        // recorded with the session
  std::size_t queue_capacity = 8;  // batches waiting for the writer
};

struct PipelineConfig {
  RegistrationConfig registration;
  TerrainConfig terrain;
  SourceMode mode = SourceMode::kLog;
  std::size_t queue_capacity = 4;  // batches between the source and the terrain stage
  std::size_t max_batches = 0;     // 0: the whole source
  // The texture stage's painter, made on the texture thread (a GL painter's context is current
  // there). Empty: no texture stage (the terrain stage makes no texture jobs).
  std::function<std::unique_ptr<TexturePainter>()> make_painter;
  std::size_t texture_queue_capacity = 4;  // batches of texture jobs waiting for the painter
  std::optional<StoreConfig> store;        // write the map to a terrain store, paging nodes
  bool deltas = false;  // every report carries a TerrainDelta (what a viewer uploads)
  // Return the heap's free pages to the kernel this often (log time; 0: never), so that a long
  // drive's resident memory stays flat (core/allocator_tuning.hpp).
  std::int64_t release_period_ns = 10'000'000'000;
};

struct StoreBatchStats {
  std::int64_t map_index = -1;  // the batch's number in the map
  bool durable = false;         // committed to the map file before this report
  double write_ms = 0.0;
  std::size_t queue_depth = 0;  // batches waiting for the writer when this one was written
  StoreWriteTimes parts;        // where write_ms went
  std::size_t voxels = 0, node_colors = 0, textures = 0;
  PagingStats paging;  // after this batch (texture counts from the texture stage)
};

struct TextureBatchStats {
  std::size_t jobs = 0;
  std::size_t texels_painted = 0;
  std::size_t textures_created = 0;
  std::size_t tdb_textures = 0;  // after this batch
  double paint_ms = 0.0;         // all of the batch's jobs
};

// What one batch did, for progress lines and summaries.
struct BatchReport {
  std::size_t index = 0;
  std::int64_t stamp_ns = 0;
  std::size_t points_sensed = 0;
  std::size_t packets = 0;  // the sensor packets of the batch (SensorBatch::packets)
  std::size_t points_without_pose = 0;
  std::size_t points_rejected = 0;  // in a batch rejected by the pose sanity check
  bool rejected = false;
  FlagMapCounters counters;
  TerrainBatchStats terrain;
  TextureBatchStats texture;
  StoreBatchStats store;
  std::size_t batches_dropped = 0;  // live: dropped before this one, the terrain stage lagging
  double read_ms = 0.0;          // source: reading and decoding the batch
  double registration_ms = 0.0;  // transform + flag map
  std::shared_ptr<TerrainDelta> delta;  // with PipelineConfig::deltas
};

struct PipelineTotals {
  std::size_t batches = 0;
  std::size_t batches_rejected = 0;
  std::size_t batches_dropped = 0;  // live mode: dropped oldest-first when the terrain stage lagged
  std::size_t queue_high_water = 0;
  std::size_t texture_queue_high_water = 0;
  std::size_t store_queue_high_water = 0;
  std::size_t store_queue_waits = 0;  // batches the stage before the writer held, its queue full: stalls
  std::size_t heap_releases = 0;  // free heap pages returned to the kernel (release_period_ns)
  std::string painter;  // the texture stage's painter ("cpu", "gl"), empty without one
  double wall_s = 0.0;
};

class TerrainPipeline {
 public:
  // Opens (and with a map to continue, checks against and takes the anchor of) the store.
  TerrainPipeline(BatchSource& source, PipelineConfig config);
  ~TerrainPipeline();

  // Runs to the end of the source (or until stop()); calls `on_batch` on this thread for every
  // processed batch, in order. Rethrows the first error of a stage thread after joining both.
  PipelineTotals run(const std::function<void(const BatchReport&)>& on_batch = {});
  void stop() {  // from any thread
    stop_.store(true);
    source_.interrupt();
  }

  // The stages' state: read it after run() returns (the terrain thread owns it meanwhile).
  const Registration& registration() const { return registration_; }
  const TerrainBuilder& terrain() const { return terrain_; }
  TerrainBuilder& terrain() { return terrain_; }
  const Diagnostics& diagnostics() const { return diagnostics_; }  // the terrain stage's warnings
  const TextureDatabase& tdb() const { return tdb_; }  // with a store: the resident textures

 private:
  struct Opened {
    PipelineConfig config;
    std::unique_ptr<MapStore> writer;
  };
  static Opened open_store(PipelineConfig config);
  TerrainPipeline(BatchSource& source, Opened opened);

  BatchSource& source_;
  PipelineConfig config_;
  Registration registration_;
  TerrainBuilder terrain_;
  TextureDatabase tdb_;
  Diagnostics diagnostics_;
  std::unique_ptr<MapStore> writer_;  // with a store; the store thread's once run() starts
  std::int64_t first_map_index_ = 0;
  bool anchor_stored_ = false;
  std::atomic<std::int64_t> committed_{-1};  // the last batch index the writer committed
  std::atomic<bool> stop_{false};
  std::atomic<bool> failed_{false};  // a stage failed: nothing waits for the writer any more
};

}  // namespace terrascope
