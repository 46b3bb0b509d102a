#pragma once
// The whole colored terrain as one PLY point cloud: every ground and nonground voxel with its
// color, reflectance, class and first-seen time (for CloudCompare, Meshlab, PDAL).

#include <filesystem>
#include <span>
#include <vector>

#include "core/terrain/voxel_map.hpp"

namespace terrascope {

// Writes the voxels of all parts (chunks, nodes: in order, one after the other) as one binary
// little-endian PLY with one vertex per voxel and the properties, in this order:
//   float x, y, z          world ENU, metres
//   uchar red, green, blue the voxel's camera color; without one (color_quality 0) the grey of
//                          its class (uncolored_voxel_rgb in core/export/export_colors.hpp:
//                          ground 96, nonground 176, unknown 136)
//   float intensity        the first point's reflectance
//   uchar class            the VoxelClass value (0 unknown, 1 ground, 2 nonground)
//   double time            stamp_ns in seconds
// Throws IoError naming the file when it cannot be written.
void write_terrain_ply(const std::filesystem::path& path, const std::vector<std::span<const ColoredVoxel>>& parts);

}  // namespace terrascope
