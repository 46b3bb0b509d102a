#include "core/pipeline/terrain_stage.hpp"

#include <algorithm>
#include <memory>
#include <vector>

namespace terrascope {
namespace {

// The viewer's copy of what the terrain stage just changed.
std::shared_ptr<TerrainDelta> make_delta(const SensorBatch& batch, const BatchRegistration& r, TerrainBuilder& terrain) {
  auto delta = std::make_shared<TerrainDelta>();
  delta->batch_index = batch.index;
  delta->stamp_ns = batch.stamp_ns;
  delta->T_world_lidar = r.T_world_lidar;
  for (const ColoredVoxel& v : terrain.batch_voxels()) {
    if (v.cls == VoxelClass::kGround) {
      ++delta->ground_voxels;
    } else {
      delta->nonground.push_back(v);
    }
  }
  // A node's mesh closes the strip to its +x, +y and +x+y neighbours with their border
  // vertices, so a changed node also changes the meshes of its -x, -y and -x-y neighbours.
  std::vector<NodeKey> keys;
  for (const NodeKey key : terrain.mdb().take_dirty()) {
    for (const NodeKey k : {key, NodeKey{key.x - 1, key.y}, NodeKey{key.x, key.y - 1}, NodeKey{key.x - 1, key.y - 1}}) {
      if (terrain.mdb().find(k) != nullptr && std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
    }
  }
  for (const NodeKey key : keys) delta->meshes.push_back(terrain.mdb().build_mesh(key));
  delta->images = batch.images;
  delta->nav = batch.nav;
  if (!r.T_world_lidar) delta->sweep = batch.lidar.points;
  return delta;
}

}  // namespace

StageWork TerrainStage::process(const ReadBatch& item, std::size_t dropped, TerrainPager* pager) {
  const SensorBatch& batch = item.batch;
  StageWork work;
  BatchReport& report = work.report.emplace();
  report.index = batch.index;
  report.stamp_ns = batch.stamp_ns;
  report.source = {.read_ms = item.read_ms, .packets = batch.packets, .batches_dropped = dropped,
                   .placement = batch.placement};
  const BatchRegistration r = registration_.process(batch);
  report.registration = r;
  report.terrain = terrain_.add(batch, r, registration_.trajectory(), &diagnostics_);
  if (config_.deltas) report.delta = make_delta(batch, r, terrain_);
  if (pager != nullptr) {
    StoreBatch& stored = work.store.emplace();
    stored.index = map_index_++;
    stored.stamp_ns = batch.stamp_ns;
    stored.T_world_lidar = r.T_world_lidar;
    if (!config_.anchor_stored && registration_.world()) {
      stored.anchor = registration_.world()->anchor();
      config_.anchor_stored = true;
    }
    std::optional<Eigen::Vector2d> robot;
    if (r.T_world_lidar) robot = r.T_world_lidar->translation().head<2>();
    pager->after_batch(registration_.flag_map(), robot, stored.index, batch.stamp_ns, stored);
    report.store.map_index = stored.index;
    report.store.paging = pager->stats();
  }
  if (config_.texturing) work.jobs = terrain_.take_texture_jobs();
  return work;
}

void TerrainStage::run(BatchQueue& in, WorkQueue& out) {
  // However the stage ends: registration no longer calls into the pager, and the next stage
  // sees the end of its input.
  struct Done {
    Registration& registration;
    WorkQueue& out;
    ~Done() {
      registration.set_window_moved_hook({});
      out.close();
    }
  } done{registration_, out};

  std::optional<TerrainPager> pager;
  if (config_.store_path) {
    pager.emplace(terrain_, std::make_unique<MapStore>(*config_.store_path, MapOpen::kRead), shared_.committed,
                  shared_.failed, config_.paging);
    registration_.set_window_moved_hook(
        [&](FlagMap& map, const std::optional<VoxelKey>& previous) { pager->on_window_moved(map, previous); });
  }
  map_index_ = config_.first_map_index;
  while (auto item = in.pop()) {
    if (!out.push(process(*item, in.dropped(), pager ? &*pager : nullptr))) return;
  }
  if (pager) {  // also after a stop: what changed since the last writes is kept
    StageWork flush;
    StoreBatch& b = flush.store.emplace();
    b.is_batch = false;
    b.index = map_index_;
    pager->finish(b);
    out.push(std::move(flush));
  }
}

}  // namespace terrascope
