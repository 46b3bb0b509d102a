#pragma once
// The ground mesh (MDB) with its node textures (TDB) as Wavefront OBJ + MTL + image files, for
// tools that read no glTF (older CAD and GIS viewers, MeshLab's texture tools).

#include <filesystem>
#include <span>

#include "core/terrain/ground_mesh.hpp"
#include "core/terrain/node_texture.hpp"
#include "core/export/texture_image.hpp"

namespace terrascope {

struct ObjOptions {
  TextureEncoding encoding;                             // how the texture files are written
  double cell_size_m = GroundMeshConfig{}.cell_size_m;  // the MDB's cell: a node is 128 cells wide
};

// The files a write_ground_obj() call wrote.
struct ObjFiles {
  std::filesystem::path obj, mtl;
  std::size_t texture_files = 0;
};

// `target` is either the .obj file to write (a path ending in ".obj", in an existing folder)
// or a directory (created if missing) that gets "ground.obj". Next to the .obj: "<stem>.mtl" and, per node textured in
// `textures` (null: none is), "textures/node_<x>_<y>.jpg" (".png" by options.encoding), the
// node's texture_image() (core/export/texture_image.hpp), north up.
//
// One "o node_<x>_<y>" group per non-empty NodeMesh with its own "v" (the positions in the axes
// of the glTF export, (e, u, −n) from world ENU (e, n, u), so that a viewer shows both files
// alike: y up), "f" (1-based, counter-clockwise seen from above, i.e. from +y) and "usemtl".
// A textured node's material "node_<x>_<y>" is white (Kd 1 1 1) with map_Kd its image; its
// vertices get "vt" u = (x − x0)/side, v = (y − y0)/side (OBJ's v runs up the image, so this
// is 1 − the glTF v), and faces "f v/vt". The strip borrowed from the +x / +y neighbour lies
// just beyond 1 in u or v: viewers that clamp show the border texels, those that repeat show
// a sliver of the opposite edge. A node without a texture uses the material "untextured", a
// plain grey (kUncoloredGroundRgb in core/export/export_colors.hpp), and faces "f v".
//
// Throws IoError naming the file or directory that cannot be created or written, Error when a
// mesh is malformed (an index out of range), ConfigError for a non-positive cell_size_m or a JPEG
// quality outside 1–100.
ObjFiles write_ground_obj(const std::filesystem::path& target, std::span<const NodeMesh> meshes,
                          const TextureDatabase* textures, const ObjOptions& options = {});

}  // namespace terrascope
