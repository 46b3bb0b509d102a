#pragma once
// The threaded pipeline (docs/architecture.md §8): a chain of stages, each a class with a run()
// on its own thread over typed queues — the source stage reads batches (source_stage.hpp), the
// terrain stage registers them (Eq. 1, Eq. 2), segments the new voxels and updates the PDB and
// MDB (terrain_stage.hpp), the texture stage paints the nodes the cameras saw into the TDB
// (texture_stage.hpp) and, with a map file (PipelineConfig::store), the store stage writes each
// batch in one transaction (store_stage.hpp) while the terrain and texture stages page nodes in
// and out (core/store/terrain_pager.hpp). TerrainPipeline only wires the chain: a stage the
// configuration does not ask for is absent. Queues are bounded — lossless back-pressure for
// logs, drop-oldest (counted) for live input between the source and the terrain stage.
// Per-batch reports come back on the caller's thread, in order, once the batch's textures are
// painted and, with a store, once it is durable.

#include <atomic>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <stop_token>

#include "core/pipeline/batch_report.hpp"
#include "core/pipeline/stage_queues.hpp"
#include "core/sensors/batch_source.hpp"
#include "core/store/map_store.hpp"
#include "core/store/terrain_pager.hpp"
#include "core/terrain/node_texture.hpp"
#include "core/terrain/registration.hpp"
#include "core/terrain/terrain_builder.hpp"
#include "core/terrain/texture_job.hpp"

namespace terrascope {

enum class SourceMode : std::uint8_t { kLog, kLive };

struct StoreConfig {
  std::filesystem::path path;  // created, or continued when it holds a map
  PagingConfig paging;
  MapWriteConfig write;            // texture versions and codec, block merges
  std::string source_name;        // recorded with the session
  std::size_t queue_capacity = 8;  // batches waiting for the writer
};

struct PipelineConfig {
  // The one grid (voxel and node size) of the map, set into the sub-configurations below when the
  // pipeline opens: unset, a continued map's own grid, else the defaults; set, it must be the
  // continued map's.
  std::optional<GridConfig> grid;
  RegistrationConfig registration;
  TerrainConfig terrain;
  SourceMode mode = SourceMode::kLog;
  std::size_t queue_capacity = 4;  // batches between the source and the terrain stage (a log)
  // Live, a batch the terrain stage cannot take is dropped (the receiver never waits): 2 s of
  // batches absorb a passing lag, a lasting one still drops.
  std::size_t live_queue_capacity = 20;
  std::size_t max_batches = 0;     // 0: the whole source
  // The texture stage's painter, made on the texture thread (a GL painter's context is current
  // there). Empty: no texture stage (the terrain stage makes no texture jobs).
  std::function<std::unique_ptr<TexturePainter>()> make_painter;
  std::size_t texture_queue_capacity = 4;  // batches of texture jobs waiting for the painter
  std::optional<StoreConfig> store;        // write the map to a terrain store, paging nodes
  bool deltas = false;  // every report carries a TerrainDelta (what a viewer uploads)
  // Return the heap's free pages to the kernel this often (log time; 0: never), so that a long
  // drive's resident memory stays flat (core/base/allocator_tuning.hpp).
  std::int64_t release_period_ns = 10'000'000'000;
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
    stop_.request_stop();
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
  StageShared shared_;
  std::stop_source stop_;
};

}  // namespace terrascope
