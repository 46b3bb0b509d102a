#include "core/export/terrain_exports.hpp"

#include <cstdio>

#include "core/base/error.hpp"
#include "core/export/gltf_export.hpp"
#include "core/export/obj_export.hpp"
#include "core/export/terrain_ply.hpp"
#include "core/export/top_view.hpp"

namespace terrascope {
namespace fs = std::filesystem;

void write_terrain_exports(const fs::path& out_dir, const TerrainExport& terrain) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw IoError(out_dir.string() + ": cannot create the output folder: " + ec.message());
  const GroundMesh& mdb = *terrain.mdb;
  std::vector<std::span<const ColoredVoxel>> voxels = terrain.nonground;
  for (const auto& [key, node] : mdb.nodes()) voxels.emplace_back(node.voxels);
  std::vector<NodeMesh> meshes;
  meshes.reserve(mdb.nodes().size());
  for (const auto& [key, node] : mdb.nodes()) meshes.push_back(mdb.build_mesh(key));

  const double cell = mdb.config().cell_size_m;
  write_terrain_ply(out_dir / "voxels.ply", voxels);
  std::printf("wrote %s\n", (out_dir / "voxels.ply").c_str());
  if (terrain.tdb != nullptr) {
    write_ground_glb(out_dir / "ground.glb", meshes, terrain.tdb, GlbOptions{.cell_size_m = cell});
    write_ground_glb(out_dir / "ground-colormesh.glb", meshes);
    const ObjFiles obj = write_ground_obj(out_dir, meshes, terrain.tdb, ObjOptions{.cell_size_m = cell});
    std::printf("wrote %s (textured), %s, %s + %s + %zu textures\n", (out_dir / "ground.glb").c_str(),
                (out_dir / "ground-colormesh.glb").c_str(), obj.obj.c_str(), obj.mtl.c_str(), obj.texture_files);
  } else {
    write_ground_glb(out_dir / "ground.glb", meshes);
    std::printf("wrote %s (color mesh)\n", (out_dir / "ground.glb").c_str());
  }
  if (!terrain.top_view_path.empty()) {
    TopViewOptions options;
    if (terrain.tdb != nullptr) options.textures = terrain.tdb, options.cell_size_m = cell;
    write_top_view_png(terrain.top_view_path, render_top_view(meshes, terrain.nonground, options));
    std::printf("wrote %s%s\n", terrain.top_view_path.c_str(), terrain.tdb != nullptr ? " (textures)" : "");
  }
  if (!terrain.color_mesh_top_view_path.empty()) {
    write_top_view_png(terrain.color_mesh_top_view_path, render_top_view(meshes, terrain.nonground, TopViewOptions{}));
    std::printf("wrote %s (color mesh)\n", terrain.color_mesh_top_view_path.c_str());
  }
}

}  // namespace terrascope
