#include "core/export/gltf_export.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

// Debian ships tinygltf as a shared library (libtinygltf.so, built with its stb image support),
// so no TINYGLTF_IMPLEMENTATION here: linking TinyGLTF::TinyGLTF keeps images possible without
// the stb headers.
#include <tiny_gltf.h>

#include "core/base/error.hpp"
#include "core/export/export_colors.hpp"
#include "core/export/texture_image.hpp"

namespace terrascope {
namespace {

// World ENU (east, north, up) to glTF's y-up frame: (e, n, u) -> (e, u, -n).
std::array<float, 3> to_gltf(const Eigen::Vector3f& enu) { return {enu.x(), enu.z(), -enu.y()}; }

float srgb_to_linear(std::uint8_t c) {
  const float s = static_cast<float>(c) / 255.0F;
  return s <= 0.04045F ? s / 12.92F : std::pow((s + 0.055F) / 1.055F, 2.4F);
}

std::string node_name(NodeKey k) { return "node_" + std::to_string(k.x) + "_" + std::to_string(k.y); }

void check_mesh(const std::filesystem::path& path, const NodeMesh& m) {
  const std::string where = path.string() + ": " + node_name(m.key) + ": ";
  if (m.colors.size() != m.positions_m.size()) throw Error(where + "color count differs from vertex count");
  if (m.indices.size() % 3 != 0) throw Error(where + "index count is not a multiple of 3");
  for (const std::uint32_t i : m.indices) {
    if (i >= m.positions_m.size()) throw Error(where + "index " + std::to_string(i) + " out of range");
  }
}

constexpr int kVertexColorMaterial = 0;  // the shared matte material, always materials[0]

// Appends `values` to buffer 0 as a new buffer view and an accessor over it; returns the accessor.
template <typename T>
int add_accessor(tinygltf::Model& model, const std::vector<T>& values, int target, int component_type, int type,
                 std::size_t count) {
  std::vector<unsigned char>& data = model.buffers[0].data;
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = data.size();  // stays 4-byte aligned: every element is 4 bytes
  view.byteLength = values.size() * sizeof(T);
  view.target = target;
  data.resize(data.size() + view.byteLength);
  std::memcpy(data.data() + view.byteOffset, values.data(), view.byteLength);
  model.bufferViews.push_back(view);

  tinygltf::Accessor accessor;
  accessor.bufferView = static_cast<int>(model.bufferViews.size() - 1);
  accessor.componentType = component_type;
  accessor.type = type;
  accessor.count = count;
  model.accessors.push_back(accessor);
  return static_cast<int>(model.accessors.size() - 1);
}

// `material` is kVertexColorMaterial (COLOR_0) or a node's textured one (TEXCOORD_0 instead:
// glTF multiplies COLOR_0 into the base color, which would tint the texture).
void add_mesh(tinygltf::Model& model, const NodeMesh& m, int material, double cell_size_m) {
  const bool textured = material != kVertexColorMaterial;
  std::vector<float> xyz, shade;  // shade: linear RGB per vertex, or its (u, v)
  xyz.reserve(3 * m.positions_m.size());
  shade.reserve(3 * m.positions_m.size());
  std::vector<double> lo(3, std::numeric_limits<double>::infinity()), hi(3, -std::numeric_limits<double>::infinity());
  for (std::size_t v = 0; v < m.positions_m.size(); ++v) {
    const std::array<float, 3> p = to_gltf(m.positions_m[v]);
    for (std::size_t a = 0; a < 3; ++a) {
      xyz.push_back(p[a]);
      lo[a] = std::min(lo[a], static_cast<double>(p[a]));
      hi[a] = std::max(hi[a], static_cast<double>(p[a]));
    }
    if (textured) {
      const std::array<float, 2> uv = node_uv(m.key, m.positions_m[v], cell_size_m);
      shade.insert(shade.end(), uv.begin(), uv.end());
      continue;
    }
    const auto& c = m.colors[v];
    const Rgb8 shown = c[3] != 0 ? Rgb8{c[0], c[1], c[2]} : kUnmappedVertexRgb;
    for (const std::uint8_t channel : shown) shade.push_back(srgb_to_linear(channel));
  }
  const std::size_t n = m.positions_m.size();
  tinygltf::Primitive prim;
  prim.mode = TINYGLTF_MODE_TRIANGLES;
  prim.material = material;
  prim.attributes["POSITION"] =
      add_accessor(model, xyz, TINYGLTF_TARGET_ARRAY_BUFFER, TINYGLTF_COMPONENT_TYPE_FLOAT, TINYGLTF_TYPE_VEC3, n);
  model.accessors.back().minValues = lo;
  model.accessors.back().maxValues = hi;
  prim.attributes[textured ? "TEXCOORD_0" : "COLOR_0"] =
      add_accessor(model, shade, TINYGLTF_TARGET_ARRAY_BUFFER, TINYGLTF_COMPONENT_TYPE_FLOAT,
                   textured ? TINYGLTF_TYPE_VEC2 : TINYGLTF_TYPE_VEC3, n);
  prim.indices = add_accessor(model, m.indices, TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER,
                              TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, m.indices.size());

  tinygltf::Mesh mesh;
  mesh.name = node_name(m.key);
  mesh.primitives.push_back(std::move(prim));
  model.meshes.push_back(std::move(mesh));
  tinygltf::Node node;
  node.name = node_name(m.key);
  node.mesh = static_cast<int>(model.meshes.size() - 1);
  model.nodes.push_back(std::move(node));
  model.scenes[0].nodes.push_back(static_cast<int>(model.nodes.size() - 1));
}

// Stores the node's texture image in buffer 0 and adds the image, texture and material that show
// it (and the one sampler they share); returns the material.
int add_texture_material(tinygltf::Model& model, const std::filesystem::path& path, const NodeTexture& texture,
                         const TextureEncoding& encoding) {
  const std::vector<std::uint8_t> bytes =
      encode_node_texture(texture, encoding, path.string() + ": " + node_name(texture.key));
  std::vector<unsigned char>& data = model.buffers[0].data;
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = data.size();
  view.byteLength = bytes.size();
  data.insert(data.end(), bytes.begin(), bytes.end());
  data.resize((data.size() + 3) / 4 * 4, 0);  // pads, so that the next accessor stays 4-byte aligned
  model.bufferViews.push_back(view);

  if (model.samplers.empty()) {
    // Clamp-to-edge: the strip borrowed from the +x / +y neighbour has u > 1 or v < 0 (node_uv).
    tinygltf::Sampler sampler;
    sampler.magFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
    sampler.minFilter = TINYGLTF_TEXTURE_FILTER_LINEAR;
    sampler.wrapS = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
    sampler.wrapT = TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
    model.samplers.push_back(sampler);
  }
  tinygltf::Image image;
  image.name = node_name(texture.key);
  image.mimeType = std::string(mime_type(encoding.format));
  image.bufferView = static_cast<int>(model.bufferViews.size() - 1);
  model.images.push_back(std::move(image));
  tinygltf::Texture tex;
  tex.sampler = 0;
  tex.source = static_cast<int>(model.images.size() - 1);
  model.textures.push_back(tex);

  tinygltf::Material material;
  material.name = node_name(texture.key);
  material.pbrMetallicRoughness.metallicFactor = 0.0;
  material.pbrMetallicRoughness.roughnessFactor = 1.0;
  material.pbrMetallicRoughness.baseColorTexture.index = static_cast<int>(model.textures.size() - 1);
  model.materials.push_back(std::move(material));
  return static_cast<int>(model.materials.size() - 1);
}

tinygltf::Model build_model(const std::filesystem::path& path, std::span<const NodeMesh> meshes,
                            const TextureDatabase* textures, const GlbOptions& options) {
  if (textures != nullptr && !(options.cell_size_m > 0)) throw ConfigError(path.string() + ": cell_size_m <= 0");
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "terrascope";
  model.scenes.resize(1);
  model.defaultScene = 0;
  model.buffers.resize(1);
  tinygltf::Material matte;
  matte.name = "terrain";
  matte.pbrMetallicRoughness.metallicFactor = 0.0;
  matte.pbrMetallicRoughness.roughnessFactor = 1.0;
  model.materials.push_back(matte);
  for (const NodeMesh& m : meshes) {
    if (m.positions_m.empty() || m.indices.empty()) continue;
    check_mesh(path, m);
    const NodeTexture* texture = textures != nullptr ? textures->find(m.key) : nullptr;
    const int material =
        texture != nullptr ? add_texture_material(model, path, *texture, options.encoding) : kVertexColorMaterial;
    add_mesh(model, m, material, options.cell_size_m);
  }
  if (model.buffers[0].data.empty()) model.buffers.clear();  // glTF forbids an empty buffer
  return model;
}

}  // namespace

void write_ground_glb(const std::filesystem::path& path, std::span<const NodeMesh> meshes) {
  write_ground_glb(path, meshes, nullptr);
}

void write_ground_glb(const std::filesystem::path& path, std::span<const NodeMesh> meshes,
                      const TextureDatabase* textures, const GlbOptions& options) {
  const tinygltf::Model model = build_model(path, meshes, textures, options);
  // Our own stream, not WriteGltfSceneToFile: tinygltf 2.7 does not check its writes.
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw IoError(path.string() + ": cannot create file");
  tinygltf::TinyGLTF gltf;
  if (!gltf.WriteGltfSceneToStream(&model, out, /*prettyPrint=*/false, /*writeBinary=*/true)) {
    throw IoError(path.string() + ": glTF serialisation failed");
  }
  out.close();
  if (!out) throw IoError(path.string() + ": write failed (disk full?)");
}

}  // namespace terrascope
