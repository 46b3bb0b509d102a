// The terrain store's paging on the simulated robot: revisits add no duplicate voxels, and
// memory stays flat while the map grows.

#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include <gtest/gtest.h>

#include "core/map_store.hpp"
#include "core/process_memory.hpp"
#include "core/sim/drives.hpp"
#include "core/sim/route.hpp"
#include "core/sim/world.hpp"
#include "core/terrain_pipeline.hpp"
#include "core/texture_painter_cpu.hpp"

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
// as many new voxels per point as the first loop (a bare 3-loop run: 19.9 M voxels for the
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
    voxels[loop] += r.counters.new_voxels;
    points[loop] += r.counters.points_seen - r.counters.points_outside;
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

// A 3-minute drive with textures at 8 m/s, twice round the route: once the first loop has
// filled the window (85 s), resident memory grows by less than the 64 MB that the 30-minute
// soak (scripts/soak.sh, at the default 3.87 m/s) allows for minutes 2 to 30. The first loop
// itself grows memory as the window fills with mapped ground (~11 MB/min here at 3.87 m/s).
TEST(TerrainPaging, ResidentMemoryStaysFlatOnAThreeMinuteDrive) {
  sim::SimConfig sim = *sim::standard_drive("default", 1, 180.0);
  sim.vehicle.route_speed_mps = 8.0;
  sim::SimSource source(sim);
  PipelineConfig config;
  config.store = StoreConfig{.path = fresh_map("flat.terrain")};
  config.make_painter = [] { return std::make_unique<CpuTexturePainter>(); };
  TerrainPipeline pipeline(source, config);
  std::vector<std::pair<double, double>> samples;
  std::int64_t first_ns = -1;
  double next_s = 0.0;
  pipeline.run([&](const BatchReport& r) {
    if (first_ns < 0) first_ns = r.stamp_ns;
    const double t = static_cast<double>(r.stamp_ns - first_ns) * 1e-9;
    if (t < next_s) return;
    next_s += 10.0;
    if (t < 100.0) return;
    samples.emplace_back(t, static_cast<double>(resident_set_bytes().value_or(0)) / 1e6);
    std::printf("t %5.0f s  heap in use %6.1f MB  resident nodes %zu, textures %zu\n", t,
                static_cast<double>(heap_in_use_bytes()) / 1e6, r.store.paging.resident_nodes,
                r.store.paging.resident_textures);
  });
  ASSERT_GE(samples.size(), 7U);
  for (const auto& [t, mb] : samples) std::printf("t %5.0f s  RSS %6.1f MB\n", t, mb);
  const double slope = slope_mb_per_min(samples);
  std::printf("RSS slope after the first loop: %.2f MB/min (28 min: %.0f MB)\n", slope, 28 * slope);
  EXPECT_LT(28.0 * slope, 64.0);
}

}  // namespace
}  // namespace terrascope
