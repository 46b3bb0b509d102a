#pragma once
// The integer key of a voxel, k = floor(p_world / voxel_size) in the ENU frame. The same key
// names a voxel in the flag map, the PDB, the MDB and the terrain store (docs/architecture.md §3).

#include <compare>
#include <cstdint>

namespace terrascope {

struct VoxelKey {
  std::int32_t x = 0;
  std::int32_t y = 0;
  std::int32_t z = 0;

  friend auto operator<=>(const VoxelKey&, const VoxelKey&) = default;
};

// A voxel seen for the first time: its key and the first point that fell into it, which
// represents the voxel from now on (paper §3.2).
struct NewVoxel {
  VoxelKey key;
  float x_m = 0.0F;  // world ENU position of the first point
  float y_m = 0.0F;
  float z_m = 0.0F;
  float intensity = 0.0F;
  std::uint32_t point_index = 0;  // index of that point in its batch's LiDAR points
  std::int64_t stamp_ns = 0;      // time of the firing that measured it
};

}  // namespace terrascope
