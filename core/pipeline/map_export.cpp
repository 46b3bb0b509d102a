#include "core/pipeline/map_export.hpp"

#include <climits>
#include <vector>

#include "core/export/terrain_exports.hpp"
#include "core/store/map_grid.hpp"
#include "core/store/terrain_at_time.hpp"

namespace terrascope {

MapExportCounts export_map(const MapStore& store, const MapMoment& at, const std::filesystem::path& out_dir,
                           const MapExportOptions& options) {
  const GroundMeshConfig mesh = stored_mesh_config(store);
  const std::vector<BatchPose> trajectory = store.trajectory();
  if (trajectory.empty()) throw StoreError(store.path().string() + ": the map holds no batch");
  const std::vector<NodeKey> keys = store.node_keys();
  const TerrainState state = [&] {
    if (at.batch) {
      for (const BatchPose& p : trajectory) {
        if (p.index == *at.batch) return terrain_after(store, keys, p, mesh);
      }
      throw StoreError(store.path().string() + ": no batch " + std::to_string(*at.batch));
    }
    const std::int64_t at_ns = at.seconds_after_start
                                   ? trajectory.front().stamp_ns + static_cast<std::int64_t>(*at.seconds_after_start * 1e9)
                                   : INT64_MAX;
    return terrain_at(store, keys, at_ns, mesh);
  }();
  TerrainExport e;
  e.nonground.emplace_back(state.nonground);
  e.mdb = &state.mdb;
  const bool textured = options.textures == MapTextures::kAlways ||
                        (options.textures == MapTextures::kWhenStored && state.tdb.size() > 0);
  e.tdb = textured ? &state.tdb : nullptr;
  e.top_view_path = options.top_view_path;
  e.color_mesh_top_view_path = options.color_mesh_top_view_path;
  write_terrain_exports(out_dir, e);
  return {.voxels = state.nonground.size() + state.ground_voxels,
          .ground_voxels = state.ground_voxels,
          .nodes = state.mdb.nodes().size(),
          .textures = state.tdb.size()};
}

}  // namespace terrascope
