#pragma once
// What hides the ground and the voxels from a camera (docs/architecture.md §5): the PDB's nonground
// voxels as small spheres and the MDB's ground mesh, in an Embree scene made of one part per
// node. update() rebuilds only what changed: voxel chunks grow in sealed blocks plus a tail, and
// a node's mesh is rebuilt when 3,000 of its vertex heights changed or its (or its neighbours')
// changes are 5 updates old — so the cost per batch follows what the batch changed, not the size
// of the map, and a ground mesh can lag the MDB by a few batches.

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/terrain/ground_mesh.hpp"
#include "core/geometry/node_key.hpp"
#include "core/terrain/voxel_map.hpp"

namespace terrascope {

struct OcclusionConfig {
  // A voxel is a sphere at its first point, of half the diagonal of a 0.1 m voxel's face: a
  // sheet of voxels is closed (inscribed spheres leave gaps a ray slips through between four of
  // them); rays leaving a voxel skip their own surface's neighbours (voxel_skip_m).
  float voxel_radius_m = 0.071F;
};

struct OcclusionStats {
  std::size_t parts = 0;          // nodes in the scene
  std::size_t parts_rebuilt = 0;  // in the last update
  std::size_t spheres = 0;
  std::size_t triangles = 0;
};

class OcclusionScene {
 public:
  explicit OcclusionScene(OcclusionConfig config = {});
  ~OcclusionScene();
  OcclusionScene(const OcclusionScene&) = delete;
  OcclusionScene& operator=(const OcclusionScene&) = delete;

  // Makes the scene hold the voxels and the ground mesh of the nodes `keys`, plus `extra`
  // voxels (a batch's new ones, not yet in the PDB). Parts of other nodes are dropped.
  void update(std::span<const NodeKey> keys, const VoxelMap& pdb, const GroundMesh& mdb,
              std::span<const ColoredVoxel> extra);

  // Whether nothing lies on the segment from `from` to `to`: no voxel beyond its first
  // `voxel_skip_m` and no ground triangle beyond its first `mesh_skip_m` (the surface the ray
  // leaves), neither within `end_skip_m` of `to` (the camera housing, the robot).
  // Thread-safe between updates.
  bool clear(const Eigen::Vector3f& from, const Eigen::Vector3f& to, float voxel_skip_m, float mesh_skip_m,
             float end_skip_m) const;

  const OcclusionStats& stats() const { return stats_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  OcclusionStats stats_;
  float radius_ = 0.06F;
  std::uint64_t updates_ = 0;
};

}  // namespace terrascope
