#include "core/terrain_at_time.hpp"

#include <cmath>
#include <string>

namespace terrascope {

std::vector<NodeKey> region_around(double x_m, double y_m, int radius, double cell_size_m) {
  const double node_m = kNodeCells * cell_size_m;
  const auto cx = static_cast<std::int32_t>(std::floor(x_m / node_m));
  const auto cy = static_cast<std::int32_t>(std::floor(y_m / node_m));
  std::vector<NodeKey> keys;
  for (std::int32_t y = cy - radius; y <= cy + radius; ++y) {
    for (std::int32_t x = cx - radius; x <= cx + radius; ++x) keys.push_back({x, y});
  }
  return keys;
}

TerrainState terrain_at(const MapStore& store, std::span<const NodeKey> region, std::int64_t at_ns,
                        const GroundMeshConfig& mesh) {
  TerrainState state{.at_ns = at_ns, .nonground = {}, .mdb = GroundMesh(mesh), .tdb = {}, .pose = {}, .ground_voxels = 0};
  const std::optional<BatchPose> last = store.batch_at(INT64_MAX);
  const bool latest = last && at_ns >= last->stamp_ns;
  state.pose = store.batch_at(at_ns);
  for (const NodeKey& key : region) {
    for (const ColoredVoxel& v : store.voxels(key, at_ns)) {
      if (v.cls == VoxelClass::kGround) {
        state.mdb.add(v);
        ++state.ground_voxels;
      } else {
        state.nonground.push_back(v);
      }
    }
    GroundNode* node = state.mdb.find(key);
    if (node == nullptr) continue;
    if (latest) {
      if (const std::optional<Blob> colors = store.node_colors(key)) {
        decode_node_colors(*colors, *node,
                           store.path().string() + ": colors of node (" + std::to_string(key.x) + ", " +
                               std::to_string(key.y) + ")");
      }
    }
    std::optional<StoredTexture> t = store.texture(key, at_ns);
    if (t && t->revision > 0) {  // revision 0: the blank texture of a node no camera had seen yet
      NodeTexture texture(key);
      texture.texels = std::move(t->texels);
      texture.revision = t->revision;
      texture.updated_ns = t->stamp_ns;
      state.tdb.insert(std::move(texture));
    }
  }
  return state;
}

}  // namespace terrascope
