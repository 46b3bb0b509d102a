// Registration throughput on the KITTI sample: our transform + flag map against the peers the
// paper discusses, all in this binary on the same points (docs/style.md §16).
//
//   ours            Eq. 1 + Eq. 2, sweep by sweep, the flag map allocated once and reused
//   ours_cold       the same with a freshly allocated flag map each run (page faults included)
//   pcl_voxelgrid   pcl::VoxelGrid over all accumulated world points at once (not incremental)
//   pcl_octree      Kammerl et al.: isVoxelOccupiedAtPoint + addPointToCloud, sweep by sweep
//   octomap         OcTree::updateNode per point, no ray casting, sweep by sweep
//   unordered_set   std::unordered_set of packed voxel keys (reserved), sweep by sweep
//
// Incremental peers pay for the same per-sweep transform as ours.

#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <unordered_set>
#include <vector>

#include <octomap/OcTree.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/octree/octree_pointcloud.h>
#include <pcl/octree/octree_search.h>
#include <pcl/point_types.h>

#include "core/terrain/flag_map.hpp"
#include "kitti_bench_data.hpp"

namespace terrascope::bench {
namespace {

constexpr double kVoxel_m = 0.1;

const KittiBenchData* data_or_skip(benchmark::State& state) {
  const KittiBenchData* d = kitti_bench_data();
  if (d == nullptr) state.SkipWithError(("KITTI sample not found at " + kitti_bench_data_path()).c_str());
  return d;
}

void finish(benchmark::State& state, const KittiBenchData& d, std::size_t voxels) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * d.total_points));
  state.counters["voxels"] = static_cast<double>(voxels);
}

// World points (relative to the ENU anchor) of one sweep, as float like the peers store them.
void transform_sweep(const Sweep& s, std::vector<Eigen::Vector3f>& out) {
  out.clear();
  const Eigen::Matrix3f R = s.T_world_lidar.linear().cast<float>();
  const Eigen::Vector3f t = s.T_world_lidar.translation().cast<float>();
  for (const LidarPoint& p : s.points) out.push_back(R * Eigen::Vector3f(p.x_m, p.y_m, p.z_m) + t);
}

void run_flag_map(FlagMap& map, const KittiBenchData& d, std::vector<NewVoxel>& out, std::size_t& voxels) {
  map.recenter(map.key_of(d.sweeps.front().T_world_lidar.translation()));
  for (const Sweep& s : d.sweeps) {
    map.maybe_shift(s.T_world_lidar.translation());
    out.clear();
    map.insert(s.points, s.T_world_lidar, s.stamp_ns, out);
    voxels += out.size();
  }
}

void BM_Ours(benchmark::State& state) {
  const KittiBenchData* d = data_or_skip(state);
  if (d == nullptr) return;
  FlagMap map(FlagMapConfig{});
  std::vector<NewVoxel> out;
  out.reserve(200'000);
  std::size_t voxels = 0;
  for (auto _ : state) {
    state.PauseTiming();
    map.clear();
    voxels = 0;
    state.ResumeTiming();
    run_flag_map(map, *d, out, voxels);
    benchmark::DoNotOptimize(out.data());
  }
  finish(state, *d, voxels);
}
BENCHMARK(BM_Ours)->Name("ours")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_OursCold(benchmark::State& state) {
  const KittiBenchData* d = data_or_skip(state);
  if (d == nullptr) return;
  std::vector<NewVoxel> out;
  out.reserve(200'000);
  std::size_t voxels = 0;
  for (auto _ : state) {
    voxels = 0;
    FlagMap map(FlagMapConfig{});
    run_flag_map(map, *d, out, voxels);
    benchmark::DoNotOptimize(out.data());
  }
  finish(state, *d, voxels);
}
BENCHMARK(BM_OursCold)->Name("ours_cold")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PclVoxelGrid(benchmark::State& state) {
  const KittiBenchData* d = data_or_skip(state);
  if (d == nullptr) return;
  auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  std::vector<Eigen::Vector3f> world;
  for (const Sweep& s : d->sweeps) {
    transform_sweep(s, world);
    for (const auto& p : world) cloud->push_back({p.x(), p.y(), p.z()});
  }
  pcl::PointCloud<pcl::PointXYZ> filtered;
  for (auto _ : state) {
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setInputCloud(cloud);
    grid.setLeafSize(kVoxel_m, kVoxel_m, kVoxel_m);
    grid.filter(filtered);
    benchmark::DoNotOptimize(filtered.data());
  }
  finish(state, *d, filtered.size());
}
BENCHMARK(BM_PclVoxelGrid)->Name("pcl_voxelgrid")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PclOctree(benchmark::State& state) {
  const KittiBenchData* d = data_or_skip(state);
  if (d == nullptr) return;
  std::vector<Eigen::Vector3f> world;
  std::size_t voxels = 0;
  for (auto _ : state) {
    auto cloud = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
    pcl::octree::OctreePointCloudSearch<pcl::PointXYZ> octree(kVoxel_m);
    octree.setInputCloud(cloud);
    for (const Sweep& s : d->sweeps) {
      transform_sweep(s, world);
      for (const auto& p : world) {
        const pcl::PointXYZ q(p.x(), p.y(), p.z());
        if (!octree.isVoxelOccupiedAtPoint(q)) octree.addPointToCloud(q, cloud);
      }
    }
    voxels = cloud->size();
  }
  finish(state, *d, voxels);
}
BENCHMARK(BM_PclOctree)->Name("pcl_octree")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_OctoMap(benchmark::State& state) {
  const KittiBenchData* d = data_or_skip(state);
  if (d == nullptr) return;
  std::vector<Eigen::Vector3f> world;
  std::size_t voxels = 0;
  for (auto _ : state) {
    octomap::OcTree tree(kVoxel_m);
    for (const Sweep& s : d->sweeps) {
      transform_sweep(s, world);
      for (const auto& p : world) tree.updateNode(octomap::point3d(p.x(), p.y(), p.z()), true);
    }
    voxels = tree.getNumLeafNodes();
  }
  finish(state, *d, voxels);
}
BENCHMARK(BM_OctoMap)->Name("octomap")->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_UnorderedSet(benchmark::State& state) {
  const KittiBenchData* d = data_or_skip(state);
  if (d == nullptr) return;
  std::vector<Eigen::Vector3f> world;
  std::size_t voxels = 0;
  auto pack = [](const Eigen::Vector3f& p) {
    const auto k = [](float v) { return static_cast<std::uint64_t>(static_cast<std::int64_t>(std::floor(v / 0.1f)) & 0x1FFFFF); };
    return (k(p.x()) << 42) | (k(p.y()) << 21) | k(p.z());
  };
  for (auto _ : state) {
    std::unordered_set<std::uint64_t> keys;
    keys.reserve(4'000'000);
    for (const Sweep& s : d->sweeps) {
      transform_sweep(s, world);
      for (const auto& p : world) keys.insert(pack(p));
    }
    voxels = keys.size();
  }
  finish(state, *d, voxels);
}
BENCHMARK(BM_UnorderedSet)->Name("unordered_set")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace terrascope::bench

BENCHMARK_MAIN();
