#pragma once
// The ground mesh (MDB) as a binary glTF 2.0 file (.glb) for Blender, MeshLab, three.js.

#include <filesystem>
#include <span>

#include "core/terrain/ground_mesh.hpp"
#include "core/terrain/node_texture.hpp"
#include "core/export/texture_image.hpp"

namespace terrascope {

struct GlbOptions {
  TextureEncoding encoding;                             // how the node textures are stored
  double cell_size_m = GroundMeshConfig{}.cell_size_m;  // the MDB's cell: a node is 128 cells wide
};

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
// (kUnmappedVertexRgb in core/export/export_colors.hpp, linear (1, 0, 1)). Indices: UNSIGNED_INT.
//
// Throws IoError naming the file when it cannot be written, Error when a mesh is malformed (an
// index out of range, a color count that is not the vertex count).
void write_ground_glb(const std::filesystem::path& path, std::span<const NodeMesh> meshes);

// The texture mesh (docs/architecture.md §4): as above, but a node whose texture is in `textures`
// (null: none is) gets its own material "node_<x>_<y>" (metallic 0, roughness 1) whose
// pbrMetallicRoughness.baseColorTexture is its texture_image() (core/export/texture_image.hpp),
// encoded as options.encoding says and stored in the buffer (image → bufferView, mimeType
// image/jpeg or image/png), sampled linearly with CLAMP_TO_EDGE in u and v. Its primitive has
// TEXCOORD_0 (float vec2, node_uv(): u = (x − x0)/side, v = 1 − (y − y0)/side from the world
// position, v = 0 at the image's top = the node's north edge); the strip borrowed from the +x / +y
// neighbour lies just beyond 1 in u or below 0 in v, where clamp-to-edge repeats the node's
// border texels. No COLOR_0 there: glTF would multiply it into the texture. The texels' bytes
// are written as they are, as the sRGB that glTF's baseColorTexture holds. A node without a
// texture keeps COLOR_0 and the shared material. Throws as above, and ConfigError for a
// non-positive cell_size_m or a JPEG quality outside 1–100.
void write_ground_glb(const std::filesystem::path& path, std::span<const NodeMesh> meshes,
                      const TextureDatabase* textures, const GlbOptions& options = {});

}  // namespace terrascope
