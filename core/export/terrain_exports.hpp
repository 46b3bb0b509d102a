#pragma once
// The terrain exports that `build` and `export` write: voxels.ply (every voxel), ground.glb
// (textured when there are textures), ground-colormesh.glb, ground.obj + .mtl + textures/,
// and the optional top views.

#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "core/terrain/ground_mesh.hpp"
#include "core/terrain/node_texture.hpp"
#include "core/terrain/voxel_map.hpp"

namespace terrascope {

struct TerrainExport {
  std::vector<std::span<const ColoredVoxel>> nonground;
  const GroundMesh* mdb = nullptr;
  const TextureDatabase* tdb = nullptr;  // null: the color mesh only
  std::string top_view_path;             // optional
  std::string color_mesh_top_view_path;  // optional
};

void write_terrain_exports(const std::filesystem::path& out_dir, const TerrainExport& terrain);

}  // namespace terrascope
