#pragma once
// What one batch changed in the terrain, copied out of the pipeline's stages for a viewer
// (docs/architecture.md §8: the UI receives TerrainDeltas and uploads only what changed). The
// terrain stage fills the voxels, meshes and pose; the texture stage adds the textures it
// painted. A delta owns its data: the stages go on while the viewer reads it.

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "core/terrain/ground_mesh.hpp"
#include "core/sensors/sensor_batch.hpp"
#include "core/terrain/voxel_map.hpp"

namespace terrascope {

struct TextureUpdate {
  NodeKey key;
  std::uint64_t revision = 0;
  std::shared_ptr<const std::vector<std::uint32_t>> texels;  // kTextureTexels XRGB, a copy
};

struct TerrainDelta {
  std::size_t batch_index = 0;
  std::int64_t stamp_ns = 0;
  std::optional<Eigen::Isometry3d> T_world_lidar;  // the robot; empty for a rejected batch
  std::vector<ColoredVoxel> nonground;             // the batch's new PDB voxels
  std::size_t ground_voxels = 0;                   // the batch's new ground voxels
  std::vector<NodeMesh> meshes;                    // nodes whose heights or vertex colors changed
  std::vector<TextureUpdate> textures;             // textures the batch's images painted
  std::vector<CameraImage> images;                 // the batch's camera images (shared pixels)
  std::vector<NavSample> nav;                      // the navigation samples of the batch
  // A batch without a pose (a capture without navigation) registers nothing: its sweep, in the
  // sensor frame, is what a viewer can show (as Velodyne's own viewer does).
  std::vector<LidarPoint> sweep;
};

// Folds `later` into `into`, as if one batch had made both changes: the voxels of both, the
// newest mesh and texture of each node, the newest image of each camera, the later pose,
// navigation and sweep. A viewer that falls behind a live robot shows the same terrain from
// fewer, larger deltas instead of holding the pipeline back.
void merge_delta(TerrainDelta& into, TerrainDelta&& later);

}  // namespace terrascope
