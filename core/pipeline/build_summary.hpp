#pragma once
// What `build` reports: totals of the terrain pipeline, the median time of every stage per
// batch and the real-time factor (log time over wall time).

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/base/median.hpp"
#include "core/pipeline/terrain_pipeline.hpp"

namespace terrascope {

struct StageTimes {
  std::vector<double> read_ms, registration_ms, segmentation_ms, color_ms, pdb_ms, mdb_ms, color_mesh_ms;
  std::vector<double> occlusion_ms, visibility_ms, texture_ms;  // batches that had views / texture jobs
};

struct BuildSummary {
  std::string source;
  std::size_t frames = 0;
  std::uint64_t points_sensed = 0;
  std::uint64_t voxels_registered = 0;
  std::uint64_t redundant_points = 0;
  std::uint64_t points_outside_window = 0;
  std::uint64_t points_without_pose = 0;
  std::uint64_t ground_voxels = 0;
  std::uint64_t nonground_voxels = 0;
  std::uint64_t colored_voxels = 0;
  std::uint64_t images_used = 0;
  std::uint64_t images_skipped = 0;
  std::size_t batches_rejected = 0;
  std::size_t batches_dropped = 0;
  std::size_t batches_empty = 0;  // no points at all
  // What placed the batches (SweepPlacement): the source's navigation, LiDAR odometry, fused;
  // and of the odometry's, those it registered degenerate or could not register.
  std::size_t placed_by_ins = 0, placed_by_lidar = 0, placed_by_fused = 0;
  std::size_t odometry_degenerate = 0, odometry_unregistered = 0;
  std::size_t nodes = 0;
  std::size_t ground_cells = 0;  // MDB vertices measured
  std::size_t warnings = 0;
  // Occlusion and textures.
  std::uint64_t voxels_occluded = 0;  // voxels whose best view was hidden
  std::uint64_t vertex_views = 0;
  std::uint64_t vertex_views_occluded = 0;
  std::uint64_t texture_jobs = 0;
  std::uint64_t views_seeing_nothing = 0;  // images that saw no ground
  std::uint64_t texels_painted = 0;
  std::string painter;                 // "cpu", "gl" or empty (no texture stage)
  std::size_t tdb_textures = 0;
  std::uint64_t tdb_bytes = 0;         // the textures in memory (raw XRGB)
  std::uint64_t tdb_observed_texels = 0;
  std::uint64_t raw_image_bytes = 0;   // of the images that were used
  // The terrain store (build --map).
  std::string map_path;
  std::size_t durable_batches = 0;
  std::size_t store_queue_high_water = 0;
  std::size_t store_queue_waits = 0;  // pushes that waited for the writer (the pipeline stalled)
  std::vector<double> store_write_ms;
  std::size_t max_store_queue_depth = 0;
  // The slowest writes (at most kSlowestWrites, slowest first) and where their time went.
  struct SlowWrite {
    std::int64_t map_index = 0;
    double write_ms = 0.0;
    std::size_t queue_depth = 0;
    std::size_t textures = 0;
    StoreWriteTimes parts;
  };
  static constexpr std::size_t kSlowestWrites = 8;
  std::vector<SlowWrite> slowest_writes;
  PagingStats paging;  // the last batch's
  std::size_t max_resident_nodes = 0, max_resident_textures = 0;
  // Resident memory over the drive: (log seconds, MB), sampled by the caller, and the heap in
  // use at the same times.
  std::vector<std::pair<double, double>> rss_mb;
  std::vector<double> heap_mb;
  std::vector<double> embree_mb;
  struct Residency {
    double pdb_mb = 0, mdb_mb = 0;  // the terrain stage's memory_bytes()
    std::size_t nodes = 0, textures = 0;  // resident (with a terrain store)
    double texture_queue_mb = 0;          // texture copies waiting for the store's writer
    double keys_mb = 0, pending_mb = 0;   // the pager's voxel keys and pending voxels (PagingStats)
  };
  std::vector<Residency> residency;  // with each rss_mb sample
  double log_duration_s = 0.0;
  double wall_s = 0.0;
  StageTimes times;
  std::int64_t first_stamp_ns = 0;

  void add(const BatchReport& report);
  double real_time_factor() const { return wall_s > 0.0 ? log_duration_s / wall_s : 0.0; }
  std::string to_json() const;
  std::string to_text() const;
};

// `voxels_total`: voxels registered up to and including this batch (the running total).
std::string format_build_line(const BatchReport& report, std::int64_t first_stamp_ns, std::uint64_t voxels_total);

}  // namespace terrascope
