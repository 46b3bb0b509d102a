// The terrain store's paging on the simulated robot: revisits add no duplicate voxels, and
// memory stays flat while the map grows.

#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "core/base/allocator_tuning.hpp"
#include "core/store/map_store.hpp"
#include "core/base/process_memory.hpp"
#include "sim/drives.hpp"
#include "sim/route.hpp"
#include "sim/world.hpp"
#include "sim/sim_source.hpp"
#include "core/store/terrain_at_time.hpp"
#include "core/pipeline/terrain_pipeline.hpp"
#include "core/terrain/texture_painter_cpu.hpp"

namespace terrascope {
namespace {

namespace fs = std::filesystem;

fs::path fresh_map(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("terrascope_paging_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path p = dir / name;
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(p.string() + suffix);
  return p;
}

// Three times round the default route at 8 m/s, LiDAR only. Without the store restoring the
// flag-map bits of mapped ground, the second and third loops register the same voxels again —
// as many new voxels per point as the first loop (a bare 3-loop run: 19.0 M voxels for the
// first loop's 6.5 M) — and verify() finds the duplicate keys.
TEST(TerrainPaging, ThreeLoopsOfTheSameStreetsAddNoDuplicateVoxels) {
  sim::SimConfig sim = *sim::standard_drive("default", 1, 1.0);
  sim.vehicle.route_speed_mps = 8.0;
  sim.render_cameras = false;
  const auto world = std::make_shared<const sim::World>(sim.world);
  const double loop_s = sim::Route(world->layout().route_waypoints, sim.corner_radius_m).length_m() / sim.vehicle.route_speed_mps;
  sim.duration_s = 3.0 * loop_s;
  sim::SimSource source(sim, world);

  const fs::path path = fresh_map("loops.terrain");
  PipelineConfig config;
  config.terrain.color = false;
  config.store = StoreConfig{.path = path};
  TerrainPipeline pipeline(source, config);
  std::uint64_t voxels[3] = {0, 0, 0}, points[3] = {0, 0, 0};
  std::int64_t first_ns = -1;
  std::size_t durable = 0;
  const PipelineTotals totals = pipeline.run([&](const BatchReport& r) {
    if (first_ns < 0) first_ns = r.stamp_ns;
    const auto loop = std::min<std::size_t>(2, static_cast<std::size_t>(static_cast<double>(r.stamp_ns - first_ns) * 1e-9 / loop_s));
    voxels[loop] += r.registration.counters.new_voxels;
    points[loop] += r.registration.counters.points_seen - r.registration.counters.points_outside;
    durable += r.store.durable ? 1U : 0U;
  });
  EXPECT_EQ(durable, totals.batches);

  const MapStore store(path, MapOpen::kView);
  const VerifyReport report = store.verify();
  for (const std::string& p : report.problems) ADD_FAILURE() << p;
  const std::uint64_t total = voxels[0] + voxels[1] + voxels[2];
  EXPECT_EQ(static_cast<std::uint64_t>(store.info().voxels), total);  // every registered voxel is stored, once

  // The first loop's share of new voxels per point is what a fresh map gets; the revisits only
  // add what they newly see (far-field returns the first pass sampled sparsely).
  const double rate1 = static_cast<double>(voxels[0]) / static_cast<double>(points[0]);
  const double rate23 = static_cast<double>(voxels[1] + voxels[2]) / static_cast<double>(points[1] + points[2]);
  std::printf("loop 1: %llu voxels (%.2f %% of points); loops 2-3: %llu (%.2f %%); 3 loops = loop 1 + %.1f %%\n",
              static_cast<unsigned long long>(voxels[0]), 100 * rate1, static_cast<unsigned long long>(voxels[1] + voxels[2]),
              100 * rate23, 100.0 * static_cast<double>(voxels[1] + voxels[2]) / static_cast<double>(voxels[0]));
  EXPECT_LT(rate23, 0.35 * rate1);
  EXPECT_LT(voxels[2], voxels[1]);  // each revisit finds less that is new
}

double slope_mb_per_min(const std::vector<std::pair<double, double>>& samples) {
  double n = 0, st = 0, sm = 0, stt = 0, stm = 0;
  for (const auto& [t, mb] : samples) n += 1, st += t, sm += mb, stt += t * t, stm += t * mb;
  return 60.0 * (n * stm - st * sm) / (n * stt - st * st);
}

// A 3-minute drive with textures at 8 m/s, twice round the route (the second time over mapped
// ground, paged back in). What stays in memory is bounded by the paging rules, not by the map:
// at most the nodes that meet the flag-map window grown by the 12.8 m hysteresis (⌈(153.6 +
// 2 · 12.8) / 12.8⌉ + 1 = 15 per side), and the textures of the nodes within 32 + 12.8 m of
// the robot (a disc of 44.8 m plus a node's diagonal: ⌈π · 62.9² / 12.8²⌉ = 76 at most).
// The slopes of the heap in use and of the resident set after the first loop must stay far
// below what keeping the map would cost: this drive registers ~2.7 M voxels a minute (48 B
// each in memory: ~130 MB/min) and writes ~100 MB of map file a minute (both printed). The bound, 30 MB/min, is
// loose because 80 s of samples rise and fall with the nodes around the robot (±30 MB); the
// 30-minute soak (scripts/soak.sh) measures the flat-memory goal itself.
TEST(TerrainPaging, ResidencyIsBoundedByThePagingRulesOnAThreeMinuteDrive) {
  configure_allocator_for_streaming();  // as the applications' main() does
  sim::SimConfig sim = *sim::standard_drive("default", 1, 180.0);
  sim.vehicle.route_speed_mps = 8.0;
  sim::SimSource source(sim);
  const fs::path path = fresh_map("flat.terrain");
  PipelineConfig config;
  config.store = StoreConfig{.path = path};
  config.make_painter = [] { return std::make_unique<CpuTexturePainter>(); };
  TerrainPipeline pipeline(source, config);
  std::vector<std::pair<double, double>> heap, rss;
  std::int64_t first_ns = -1;
  double next_s = 100.0;
  std::size_t max_nodes = 0, max_textures = 0, loaded = 0, textures_loaded = 0;
  std::uint64_t voxels = 0;
  pipeline.run([&](const BatchReport& r) {
    if (first_ns < 0) first_ns = r.stamp_ns;
    voxels += r.registration.counters.new_voxels;
    max_nodes = std::max(max_nodes, r.store.paging.resident_nodes);
    max_textures = std::max(max_textures, r.store.paging.resident_textures);
    loaded = r.store.paging.nodes_loaded;
    textures_loaded = r.store.paging.textures_loaded;
    const double t = static_cast<double>(r.stamp_ns - first_ns) * 1e-9;
    if (t < next_s) return;
    next_s += 2.0;
    heap.emplace_back(t, static_cast<double>(heap_in_use_bytes()) / 1e6);
    rss.emplace_back(t, static_cast<double>(resident_set_bytes().value_or(0)) / 1e6);
    if (heap.size() % 5 == 1) {
      std::printf("t %5.0f s  heap in use %6.1f MB  RSS %6.1f MB  resident nodes %zu, textures %zu\n", t,
                  heap.back().second, rss.back().second, r.store.paging.resident_nodes, r.store.paging.resident_textures);
    }
  });
  ASSERT_GE(heap.size(), 30U);
  const double minutes = heap.back().first / 60.0;
  std::printf("%.2f M voxels a minute, %.0f MB of map file a minute\n", static_cast<double>(voxels) / 1e6 / minutes,
              static_cast<double>(fs::file_size(path)) / 1e6 / minutes);
  std::printf("after the first loop: heap in use %+.2f MB/min, RSS %+.2f MB/min; at most %zu nodes, %zu textures "
              "resident; %zu nodes and %zu textures read back\n",
              slope_mb_per_min(heap), slope_mb_per_min(rss), max_nodes, max_textures, loaded, textures_loaded);
  EXPECT_LT(slope_mb_per_min(heap), 30.0);
  EXPECT_LT(slope_mb_per_min(rss), 30.0);
  EXPECT_LE(max_nodes, 15U * 15U);
  EXPECT_LE(max_textures, 76U);
  EXPECT_GT(loaded, 0U);           // the second loop paged nodes back in…
  EXPECT_GT(textures_loaded, 0U);  // …and their textures, to refine them
  EXPECT_EQ(static_cast<std::uint64_t>(MapStore(path, MapOpen::kView).info().nodes) > max_nodes, true)
      << "the map must outgrow memory for this test to mean anything";
}

// A writer that falls behind must not pile up texture copies: with a budget of one byte, a
// due texture is handed to the writer only while it has no texture bytes left to write, so at
// most one texture's copy (512 × 512 XRGB texels, 1 MiB) is ever queued. What was put off is
// written later: at the end every resident texture is in the store as painted last.
TEST(TerrainPaging, TextureWritesPutOffWhileTheWriterIsBehindAreWrittenLater) {
  sim::SimConfig sim = *sim::standard_drive("default", 3, 4.0);
  sim::SimSource source(sim);
  const fs::path path = fresh_map("deferred.terrain");
  PipelineConfig config;
  config.store = StoreConfig{.path = path};
  config.store->paging.max_texture_bytes_queued = 1;
  config.make_painter = [] { return std::make_unique<CpuTexturePainter>(); };
  TerrainPipeline pipeline(source, config);
  std::size_t max_queued = 0, deferred = 0;
  pipeline.run([&](const BatchReport& r) {
    max_queued = std::max(max_queued, r.store.paging.texture_bytes_queued);
    deferred = r.store.paging.textures_deferred;
  });
  EXPECT_LE(max_queued, std::size_t{512} * 512 * 4);
  EXPECT_GT(deferred, 0U) << "the budget never held a write back: the test means nothing";

  const MapStore store(path, MapOpen::kView);
  for (const std::string& p : store.verify().problems) ADD_FAILURE() << p;
  ASSERT_GT(pipeline.tdb().size(), 0U);
  for (const auto& [key, texture] : pipeline.tdb().textures()) {
    const std::optional<StoredTexture> stored = store.texture(key);
    ASSERT_TRUE(stored.has_value()) << "node " << key.x << ", " << key.y;
    EXPECT_EQ(stored->revision, texture.revision);
    EXPECT_TRUE(stored->texels == texture.texels) << "node " << key.x << ", " << key.y;
  }
}

}  // namespace
}  // namespace terrascope

namespace terrascope {
namespace {

// Scrubbing shows terrain_after(batch): its voxel count at every batch must equal the running
// total the pipeline reported (what `terrascope-cli build` prints), on a drive long enough to
// page nodes out; and the newest batch gives the whole map.
TEST(TerrainAtTime, TheStateAfterEachBatchHasTheRunningVoxelTotalOfTheBuild) {
  const fs::path map = fresh_map("after.terrain");
  sim::SimConfig config = *sim::standard_drive("default", 7, 6.0);
  config.render_cameras = false;
  sim::SimSource source(config);
  PipelineConfig pipeline_config;
  pipeline_config.terrain.color = false;
  pipeline_config.store = StoreConfig{.path = map};
  std::vector<std::size_t> running;
  {
    TerrainPipeline pipeline(source, pipeline_config);
    std::size_t total = 0;
    pipeline.run([&](const BatchReport& r) { running.push_back(total += r.registration.counters.new_voxels); });
  }
  const MapStore store(map, MapOpen::kRead);
  const std::vector<BatchPose> trajectory = store.trajectory();
  ASSERT_EQ(trajectory.size(), running.size());
  const std::vector<NodeKey> keys = store.node_keys();
  for (const std::size_t b : {std::size_t{0}, running.size() / 3, running.size() / 2, running.size() - 1}) {
    const TerrainState state = terrain_after(store, keys, trajectory[b]);
    EXPECT_EQ(state.nonground.size() + state.ground_voxels, running[b]) << "batch " << b;
    ASSERT_TRUE(state.pose.has_value());
    EXPECT_EQ(state.pose->index, trajectory[b].index);
  }
  EXPECT_LT(running[running.size() / 3], running.back());  // the cuts differ
}

}  // namespace
}  // namespace terrascope
