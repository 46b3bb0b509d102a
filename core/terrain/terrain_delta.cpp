#include "core/terrain/terrain_delta.hpp"

#include <algorithm>
#include <iterator>

namespace terrascope {
namespace {

// Replaces the element of `into` that `same` matches with each of `later`'s, or appends it.
template <typename T, typename Same>
void newest_of_each(std::vector<T>& into, std::vector<T>&& later, Same same) {
  for (T& item : later) {
    const auto at = std::find_if(into.begin(), into.end(), [&](const T& old) { return same(old, item); });
    if (at != into.end()) {
      *at = std::move(item);
    } else {
      into.push_back(std::move(item));
    }
  }
}

}  // namespace

void merge_delta(TerrainDelta& into, TerrainDelta&& later) {
  into.batch_index = later.batch_index;
  into.stamp_ns = later.stamp_ns;
  if (later.T_world_lidar) into.T_world_lidar = later.T_world_lidar;
  into.nonground.insert(into.nonground.end(), std::make_move_iterator(later.nonground.begin()),
                        std::make_move_iterator(later.nonground.end()));
  into.ground_voxels += later.ground_voxels;
  newest_of_each(into.meshes, std::move(later.meshes), [](const NodeMesh& a, const NodeMesh& b) { return a.key == b.key; });
  newest_of_each(into.textures, std::move(later.textures),
                 [](const TextureUpdate& a, const TextureUpdate& b) { return a.key == b.key; });
  newest_of_each(into.images, std::move(later.images),
                 [](const CameraImage& a, const CameraImage& b) { return a.camera_index == b.camera_index; });
  if (!later.nav.empty()) into.nav = std::move(later.nav);
  into.sweep = std::move(later.sweep);
}

}  // namespace terrascope
