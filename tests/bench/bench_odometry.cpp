// LiDAR odometry speed (issue 23's bar: ≤ 20 ms per HDL-64E sweep on one core): the KITTI sample's
// 50 sweeps through LidarOdometry, each iteration a whole drive from a fresh odometry (the first
// sweep starts the map, the other 49 are registered). Manual time: the odometry's process() only;
// the sweeps are loaded once before. Reported per sweep.

#include <chrono>

#include <benchmark/benchmark.h>

#include "core/odometry/lidar_odometry.hpp"
#include "kitti_bench_data.hpp"

namespace terrascope::bench {
namespace {

void BM_KittiOdometry(benchmark::State& state) {
  const KittiBenchData* data = kitti_bench_data();
  if (data == nullptr) {
    state.SkipWithError(("KITTI sample not found at " + kitti_bench_data_path()).c_str());
    return;
  }
  odometry::OdometryConfig config;
  config.plane_min_thinness = state.range(0) != 0 ? 0.7 : 2.0;  // 0: point-to-point everywhere
  std::size_t sweeps = 0;
  for (auto _ : state) {
    odometry::LidarOdometry odometry(config, data->sweeps.front().T_world_lidar);
    double seconds = 0.0;
    for (const Sweep& s : data->sweeps) {
      const FiringSpan span{s.stamp_ns, 0, static_cast<std::uint32_t>(s.points.size())};
      const auto t0 = std::chrono::steady_clock::now();
      const odometry::SweepEstimate e = odometry.process(odometry::SweepInput{s.stamp_ns, s.points, {&span, 1}});
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      benchmark::DoNotOptimize(e.T_map_lidar);
    }
    state.SetIterationTime(seconds / static_cast<double>(data->sweeps.size()));
    sweeps += data->sweeps.size();
  }
  state.counters["sweeps"] = static_cast<double>(sweeps);
}

BENCHMARK(BM_KittiOdometry)->Name("odometry/kitti_hdl64e_sweep/plane")->Arg(1)->Unit(benchmark::kMillisecond)->UseManualTime();
BENCHMARK(BM_KittiOdometry)->Name("odometry/kitti_hdl64e_sweep/point")->Arg(0)->Unit(benchmark::kMillisecond)->UseManualTime();

}  // namespace
}  // namespace terrascope::bench
