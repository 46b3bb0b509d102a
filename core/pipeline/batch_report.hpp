#pragma once
// What one batch did in each stage of the pipeline (docs/architecture.md §8), for progress
// lines, summaries and the viewer. A report embeds each stage's own result.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "core/store/map_store.hpp"
#include "core/store/terrain_pager.hpp"
#include "core/terrain/registration.hpp"
#include "core/terrain/terrain_builder.hpp"
#include "core/terrain/terrain_delta.hpp"

namespace terrascope {

struct SourceBatchStats {
  double read_ms = 0.0;             // reading and decoding the batch
  std::size_t packets = 0;          // the sensor packets of the batch (SensorBatch::packets)
  std::size_t batches_dropped = 0;  // live: dropped before this one, the terrain stage lagging
  SweepPlacement placement;         // what placed the sweep (the source's navigation or the odometry)
};

struct TextureBatchStats {
  std::size_t jobs = 0;
  std::size_t texels_painted = 0;
  std::size_t textures_created = 0;
  std::size_t tdb_textures = 0;  // after this batch
  double paint_ms = 0.0;         // all of the batch's jobs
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

struct BatchReport {
  std::size_t index = 0;
  std::int64_t stamp_ns = 0;
  SourceBatchStats source;
  RegistrationStats registration;  // transform + flag map (Eq. 1, Eq. 2)
  TerrainBatchStats terrain;
  TextureBatchStats texture;
  StoreBatchStats store;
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

}  // namespace terrascope
