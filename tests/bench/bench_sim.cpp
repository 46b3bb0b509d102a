// Simulator speed: LiDAR rays/s (the HDL-32E needs 32 × 12 × 1,808 = 694,272 rays/s in real
// time), packets/s through encode + decode, and camera frames/s.

#include <benchmark/benchmark.h>

#include <memory>

#include "sim/sim_camera.hpp"
#include "sim/sim_lidar.hpp"
#include "sim/sim_rig.hpp"
#include "sim/sim_source.hpp"

namespace terrascope::sim {
namespace {

std::shared_ptr<const World> world() {
  static const auto w = std::make_shared<const World>(WorldConfig{});
  return w;
}

Eigen::Isometry3d street_pose() {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(1.5708, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.0, -60.0, world()->ground_height_m(0.0, -60.0) + 1.9);
  return T;
}

void BM_LidarRays(benchmark::State& state) {
  const Eigen::Isometry3d T = street_pose();
  std::int64_t n = 0;
  for (auto _ : state) {
    const auto az = static_cast<std::uint16_t>((n * 166) % 36000);
    benchmark::DoNotOptimize(fire(*world(), T, az, n));
    ++n;
  }
  state.SetItemsProcessed(state.iterations() * hdl32e::kLasers);
  state.counters["rays/s"] = benchmark::Counter(static_cast<double>(state.iterations() * hdl32e::kLasers),
                                                benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LidarRays)->Name("lidar_rays")->UseRealTime();

// Whole sweeps from the simulated robot: fire, encode packets, decode, navigation.
void BM_SimSweeps(benchmark::State& state) {
  SimConfig c;
  c.duration_s = 1e6;
  c.render_cameras = false;
  SimSource sim(c, world());
  std::size_t i = 0;
  std::size_t packets = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(sim.read(i++));
    packets += sim.packets().size();
  }
  state.counters["packets/s"] = benchmark::Counter(static_cast<double>(packets), benchmark::Counter::kIsRate);
  state.counters["x_real_time"] = benchmark::Counter(static_cast<double>(state.iterations()) * 0.1, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimSweeps)->Name("sim_sweeps")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CameraFrame(benchmark::State& state) {
  const RigCalibration rig = make_sim_rig();
  const Eigen::Isometry3d T = street_pose();
  const int threads = static_cast<int>(state.range(0));
  for (auto _ : state) benchmark::DoNotOptimize(render_camera(*world(), rig.cameras[0], T, threads));
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_CameraFrame)->Name("camera_frame")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace terrascope::sim

BENCHMARK_MAIN();
