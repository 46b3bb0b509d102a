// The terrain stage per batch, on registered batches recorded once: ground segmentation
// (budget 1 ms a batch; the paper: 0.527 ms) and the PDB + MDB update (budget 2 ms), on the
// KITTI sample (HDL-64E, ~31k new voxels a batch) and a 20 s simulator drive (HDL-32E).
// Each iteration replays the whole drive through a fresh terrain stage (segmentation needs
// the MDB the earlier batches built); counters give the mean and median per batch.

#include <algorithm>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/base/allocator_tuning.hpp"
#include "core/pipeline/build_summary.hpp"
#include "core/logs/kitti_raw_reader.hpp"
#include "core/terrain/registration.hpp"
#include "sim/drives.hpp"
#include "core/terrain/terrain_builder.hpp"
#include "kitti_bench_data.hpp"

namespace terrascope::bench {
namespace {

struct RecordedDrive {
  std::vector<SensorBatch> batches;  // without images
  std::vector<BatchRegistration> registrations;
  Trajectory trajectory;  // the stage needs one only to place images; there are none
};

std::unique_ptr<RecordedDrive> record(BatchSource& source) {
  auto drive = std::make_unique<RecordedDrive>();
  Registration reg;
  for (std::size_t i = 0; i < source.size(); ++i) {
    SensorBatch b = source.read(i);
    drive->registrations.push_back(reg.process(b));
    b.lidar = {};  // the stage reads only the registration
    drive->batches.push_back(std::move(b));
  }
  drive->trajectory = reg.trajectory();
  return drive;
}

const RecordedDrive* kitti_drive() {
  static const std::unique_ptr<RecordedDrive> drive = []() -> std::unique_ptr<RecordedDrive> {
    if (kitti_bench_data() == nullptr) return nullptr;
    KittiRawReader reader(kitti_bench_data_path(), KittiReaderOptions{.load_images = false});
    return record(reader);
  }();
  return drive.get();
}

const RecordedDrive* sim_drive() {
  static const std::unique_ptr<RecordedDrive> drive = [] {
    sim::SimConfig config = *sim::standard_drive("default", 1, 20.0);
    config.render_cameras = false;
    sim::SimSource source(config);
    return record(source);
  }();
  return drive.get();
}

void replay(benchmark::State& state, const RecordedDrive* drive, GroundMethod method) {
  if (drive == nullptr) {
    state.SkipWithError(("KITTI sample not found at " + kitti_bench_data_path()).c_str());
    return;
  }
  std::vector<double> seg, update;
  std::size_t voxels = 0, patches = 0, from_mdb = 0, replaced = 0;
  for (auto _ : state) {
    TerrainConfig config;
    config.color = false;
    config.segmentation.method = method;
    TerrainBuilder terrain(config);
    double total_ms = 0.0;
    for (std::size_t i = 0; i < drive->batches.size(); ++i) {
      const TerrainBatchStats s = terrain.add(drive->batches[i], drive->registrations[i], drive->trajectory);
      if (drive->registrations[i].voxels.empty()) continue;
      seg.push_back(s.segmentation_ms);
      update.push_back(s.pdb_ms + s.mdb_ms);
      total_ms += s.segmentation_ms + s.pdb_ms + s.mdb_ms;
      voxels += drive->registrations[i].voxels.size();
      patches += s.segmentation.patches;
      from_mdb += s.segmentation.patches_from_mdb;
      replaced += s.segmentation.patches_replaced;
    }
    state.SetIterationTime(total_ms * 1e-3);
  }
  const auto mean = [](const std::vector<double>& v) {
    double s = 0.0;
    for (const double x : v) s += x;
    return v.empty() ? 0.0 : s / static_cast<double>(v.size());
  };
  state.counters["seg_ms_median"] = median(seg);
  state.counters["seg_ms_mean"] = mean(seg);
  state.counters["pdb_mdb_ms_median"] = median(update);
  state.counters["pdb_mdb_ms_mean"] = mean(update);
  const auto per_batch = [&](std::size_t n) {
    return seg.empty() ? 0.0 : static_cast<double>(n) / static_cast<double>(seg.size());
  };
  state.counters["voxels_per_batch"] = per_batch(voxels);
  if (method == GroundMethod::kLocalHistogram) {
    state.counters["patches_per_batch"] = per_batch(patches);
    state.counters["from_mdb_per_batch"] = per_batch(from_mdb);
    state.counters["replaced_per_batch"] = per_batch(replaced);
  }
}

void BM_KittiLocal(benchmark::State& s) { replay(s, kitti_drive(), GroundMethod::kLocalHistogram); }
void BM_KittiPaper(benchmark::State& s) { replay(s, kitti_drive(), GroundMethod::kGlobalHistogram); }
void BM_SimLocal(benchmark::State& s) { replay(s, sim_drive(), GroundMethod::kLocalHistogram); }
void BM_SimPaper(benchmark::State& s) { replay(s, sim_drive(), GroundMethod::kGlobalHistogram); }
BENCHMARK(BM_KittiLocal)->Name("terrain/kitti/local")->Unit(benchmark::kMillisecond)->UseManualTime();
BENCHMARK(BM_KittiPaper)->Name("terrain/kitti/paper")->Unit(benchmark::kMillisecond)->UseManualTime();
BENCHMARK(BM_SimLocal)->Name("terrain/sim/local")->Unit(benchmark::kMillisecond)->UseManualTime();
BENCHMARK(BM_SimPaper)->Name("terrain/sim/paper")->Unit(benchmark::kMillisecond)->UseManualTime();

}  // namespace
}  // namespace terrascope::bench
