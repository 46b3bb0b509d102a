#pragma once
// The ground mesh (MDB) as a binary glTF 2.0 file (.glb) for Blender, MeshLab, three.js.

#include <filesystem>
#include <span>

#include "core/ground_mesh.hpp"

namespace terrascope {

// Writes one glTF mesh and one node per non-empty NodeMesh (both named "node_<x>_<y>" after
// the node key), all in one buffer and one scene, sharing one matte material (metallic 0,
// roughness 1, white base color) that the vertex colors multiply.
//
// Axes: glTF is y-up and Blender's importer turns glTF (x, y, z) into Blender (x, −z, y), so
// each world ENU position (e, n, u) is written as glTF (e, u, −n) — a rotation of −90° about x
// baked into the vertices (no root-node transform). Blender then shows ENU unchanged: x east,
// y north, z up; triangles stay counter-clockwise seen from above, i.e. front faces up.
// POSITION: float vec3 in those glTF coordinates, with min/max. COLOR_0: float vec3, linear
// (the cameras' sRGB decoded, as glTF requires); a vertex no camera saw (A = 0) is magenta
// (kUnmappedVertexRgb in core/export_colors.hpp, linear (1, 0, 1)). Indices: UNSIGNED_INT.
//
// Throws IoError naming the file when it cannot be written, Error when a mesh is malformed (an
// index out of range, a color count that is not the vertex count).
void write_ground_glb(const std::filesystem::path& path, std::span<const NodeMesh> meshes);

}  // namespace terrascope
