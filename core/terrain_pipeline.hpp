#pragma once
// The threaded pipeline (ARCHITECTURE.md §8): a source thread reads batches, a second thread
// registers them (Eq. 1, Eq. 2), segments the new voxels and updates the PDB and MDB, and a
// third paints the nodes the cameras saw into the TDB (the texture stage, fed by the terrain
// stage's texture jobs). Stages are joined by bounded queues — lossless back-pressure for logs,
// drop-oldest (counted) for live input between the source and the terrain stage. Per-batch
// reports come back on the caller's thread, in order, once the batch's textures are painted.
// The store stage joins as a further thread.

#include <atomic>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <string>

#include "core/batch_source.hpp"
#include "core/registration.hpp"
#include "core/node_texture.hpp"
#include "core/terrain_builder.hpp"
#include "core/texture_job.hpp"

namespace terrascope {

enum class SourceMode : std::uint8_t { kLog, kLive };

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
  std::size_t points_without_pose = 0;
  std::size_t points_rejected = 0;  // in a batch rejected by the pose sanity check
  bool rejected = false;
  FlagMapCounters counters;
  TerrainBatchStats terrain;
  TextureBatchStats texture;
  double read_ms = 0.0;          // source: reading and decoding the batch
  double registration_ms = 0.0;  // transform + flag map
};

struct PipelineTotals {
  std::size_t batches = 0;
  std::size_t batches_rejected = 0;
  std::size_t batches_dropped = 0;  // live mode: dropped oldest-first when the terrain stage lagged
  std::size_t queue_high_water = 0;
  std::size_t texture_queue_high_water = 0;
  std::string painter;  // the texture stage's painter ("cpu", "gl"), empty without one
  double wall_s = 0.0;
};

class TerrainPipeline {
 public:
  TerrainPipeline(BatchSource& source, PipelineConfig config);

  // Runs to the end of the source (or until stop()); calls `on_batch` on this thread for every
  // processed batch, in order. Rethrows the first error of a stage thread after joining both.
  PipelineTotals run(const std::function<void(const BatchReport&)>& on_batch = {});
  void stop() { stop_.store(true); }  // from any thread

  // The stages' state: read it after run() returns (the terrain thread owns it meanwhile).
  const Registration& registration() const { return registration_; }
  const TerrainBuilder& terrain() const { return terrain_; }
  TerrainBuilder& terrain() { return terrain_; }
  const Diagnostics& diagnostics() const { return diagnostics_; }  // the terrain stage's warnings
  const TextureDatabase& tdb() const { return tdb_; }

 private:
  BatchSource& source_;
  PipelineConfig config_;
  Registration registration_;
  TerrainBuilder terrain_;
  TextureDatabase tdb_;
  Diagnostics diagnostics_;
  std::atomic<bool> stop_{false};
};

}  // namespace terrascope
