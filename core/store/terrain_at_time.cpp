#include "core/store/terrain_at_time.hpp"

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

namespace {

struct Cut {
  std::int64_t voxels_ns = INT64_MAX;  // first seen by
  std::int64_t max_batch = INT64_MAX;  // in batches up to
  std::int64_t textures_ns = INT64_MAX;
  bool latest = false;  // the stored color-mesh colors apply
};

TerrainState read_state(const MapStore& store, std::span<const NodeKey> region, const Cut& cut,
                        std::optional<BatchPose> pose, const GroundMeshConfig& mesh) {
  TerrainState state{.at_ns = cut.textures_ns, .nonground = {}, .mdb = GroundMesh(mesh), .tdb = {},
                     .pose = std::move(pose), .ground_voxels = 0};
  for (const NodeKey& key : region) {
    for (const ColoredVoxel& v : store.voxels(key, cut.voxels_ns, cut.max_batch)) {
      if (v.cls == VoxelClass::kGround) {
        state.mdb.add(v);
        ++state.ground_voxels;
      } else {
        state.nonground.push_back(v);
      }
    }
    GroundNode* node = state.mdb.find(key);
    if (node == nullptr) continue;
    if (cut.latest) {
      if (const std::optional<Blob> colors = store.node_colors(key)) {
        decode_node_colors(*colors, *node,
                           store.path().string() + ": colors of node (" + std::to_string(key.x) + ", " +
                               std::to_string(key.y) + ")");
      }
    }
    std::optional<StoredTexture> t = store.texture(key, cut.textures_ns);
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

}  // namespace

TerrainState terrain_at(const MapStore& store, std::span<const NodeKey> region, std::int64_t at_ns,
                        const GroundMeshConfig& mesh) {
  const std::optional<BatchPose> last = store.batch_at(INT64_MAX);
  const Cut cut{.voxels_ns = at_ns, .max_batch = INT64_MAX, .textures_ns = at_ns,
                .latest = last && at_ns >= last->stamp_ns};
  return read_state(store, region, cut, store.batch_at(at_ns), mesh);
}

TerrainState terrain_after(const MapStore& store, std::span<const NodeKey> region, const BatchPose& batch,
                           const GroundMeshConfig& mesh) {
  const std::optional<BatchPose> last = store.batch_at(INT64_MAX);
  // By time, not batch number: a node's merged block carries its last batch's number only.
  const Cut cut{.voxels_ns = store.last_voxel_ns_through(batch.index), .max_batch = INT64_MAX,
                .textures_ns = batch.stamp_ns,
                .latest = last && batch.index >= last->index};
  TerrainState state = read_state(store, region, cut, batch, mesh);
  return state;
}

}  // namespace terrascope
