#pragma once
// The terrain of a region as it was at time t, read from a map file (docs/architecture.md §6): what
// timeline scrubbing shows. Voxels are those first seen by t; the ground mesh is the replay of
// the ground voxels first seen by t (so vertex heights are exactly those of t); each node's
// texture is its newest stored version stamped by t (versions are kept at a bounded rate, so
// this may be up to one version period older than t, never newer).

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "core/geometry/grid.hpp"
#include "core/terrain/ground_mesh.hpp"
#include "core/store/map_store.hpp"
#include "core/terrain/node_texture.hpp"

namespace terrascope {

struct TerrainState {
  std::int64_t at_ns = 0;
  std::vector<ColoredVoxel> nonground;
  GroundMesh mdb;
  TextureDatabase tdb;  // the nodes a camera had seen by t, with their texture version of t
  std::optional<BatchPose> pose;  // the robot at the last batch by t
  std::size_t ground_voxels = 0;
};

// The nodes of the map within `radius` nodes of (x, y) in world ENU metres: (2r + 1)² keys.
std::vector<NodeKey> region_around(double x_m, double y_m, int radius,
                                   double cell_size_m = GridConfig{}.cell_size_m());

// `at_ns` at or past the map's last batch gives the latest state, with the stored color-mesh
// colors; earlier, vertex colors are those of the ground voxels seen by t.
TerrainState terrain_at(const MapStore& store, std::span<const NodeKey> region, std::int64_t at_ns,
                        const GroundMeshConfig& mesh = {});

// The terrain right after batch `batch` was mapped: the voxels of batches up to it (whatever
// their first-seen times within the batch), textures stamped by the batch's time. This is what
// a viewer showed when that batch came in, and what the CLI's running totals count.
TerrainState terrain_after(const MapStore& store, std::span<const NodeKey> region, const BatchPose& batch,
                           const GroundMeshConfig& mesh = {});

}  // namespace terrascope
