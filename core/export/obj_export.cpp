#include "core/export/obj_export.hpp"

#include <charconv>
#include <fstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "core/base/error.hpp"
#include "core/export/export_colors.hpp"

namespace terrascope {
namespace {

constexpr std::string_view kUntexturedMaterial = "untextured";

std::string node_name(NodeKey k) { return "node_" + std::to_string(k.x) + "_" + std::to_string(k.y); }

// The shortest text that reads back as the same float: exact, and no longer than needed.
void append_number(std::string& out, float value) {
  char buf[32];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof buf, value);
  out.append(buf, r.ptr);
}

void make_directory(const std::filesystem::path& dir) {
  std::error_code ec;
  if (dir.empty() || std::filesystem::is_directory(dir, ec)) return;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError(dir.string() + ": cannot create directory: " + ec.message());
}

void write_file(const std::filesystem::path& path, std::string_view bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw IoError(path.string() + ": cannot create file");
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw IoError(path.string() + ": write failed (disk full?)");
}

void check_mesh(const std::filesystem::path& path, const NodeMesh& m) {
  const std::string where = path.string() + ": " + node_name(m.key) + ": ";
  if (m.indices.size() % 3 != 0) throw Error(where + "index count is not a multiple of 3");
  for (const std::uint32_t i : m.indices) {
    if (i >= m.positions_m.size()) throw Error(where + "index " + std::to_string(i) + " out of range");
  }
}

void write_texture(const std::filesystem::path& file, const NodeTexture& texture, const TextureEncoding& encoding) {
  const std::vector<std::uint8_t> bytes = encode_node_texture(texture, encoding, file.string());
  write_file(file, {reinterpret_cast<const char*>(bytes.data()), bytes.size()});
}

// One node's group. OBJ numbers "v" and "vt" 1-based across the whole file: this node's follow
// `first` earlier "v" and `first_vt` earlier "vt" (only textured nodes have them).
std::string group_text(const NodeMesh& m, std::string_view material, bool textured, double cell_size_m,
                       std::size_t first, std::size_t first_vt) {
  std::string out = "o " + node_name(m.key) + "\nusemtl " + std::string(material) + "\n";
  for (const Eigen::Vector3f& p : m.positions_m) {
    // ENU (e, n, u) as the glTF export writes it: (e, u, −n).
    out += "v ";
    append_number(out, p.x()), out += ' ';
    append_number(out, p.z()), out += ' ';
    append_number(out, -p.y()), out += '\n';
  }
  if (textured) {
    for (const Eigen::Vector3f& p : m.positions_m) {
      const std::array<float, 2> uv = node_uv(m.key, p, cell_size_m);
      out += "vt ";
      append_number(out, uv[0]), out += ' ';
      append_number(out, 1.0F - uv[1]), out += '\n';  // OBJ's v runs up the image, glTF's down
    }
  }
  for (std::size_t t = 0; t < m.indices.size(); t += 3) {
    out += 'f';
    for (std::size_t k = 0; k < 3; ++k) {
      const std::string v = std::to_string(first + m.indices[t + k] + 1);
      out += ' ' + v;
      if (textured) out += '/' + std::to_string(first_vt + m.indices[t + k] + 1);
    }
    out += '\n';
  }
  return out;
}

std::string untextured_material() {
  std::string out = "\nnewmtl " + std::string(kUntexturedMaterial) + "\nKd";
  for (const std::uint8_t c : kUncoloredGroundRgb) out += ' ', append_number(out, static_cast<float>(c) / 255.0F);
  return out + "\nKs 0 0 0\nillum 1\n";
}

}  // namespace

ObjFiles write_ground_obj(const std::filesystem::path& target, std::span<const NodeMesh> meshes,
                          const TextureDatabase* textures, const ObjOptions& options) {
  if (textures != nullptr && !(options.cell_size_m > 0)) throw ConfigError(target.string() + ": cell_size_m <= 0");
  const bool is_file = target.extension() == ".obj";
  const std::filesystem::path dir = is_file ? target.parent_path() : target;
  ObjFiles files;
  files.obj = is_file ? target : dir / "ground.obj";
  files.mtl = std::filesystem::path(files.obj).replace_extension(".mtl");
  if (!is_file) make_directory(dir);  // a named .obj file's folder must exist, as for the other exports

  std::ofstream obj(files.obj, std::ios::binary | std::ios::trunc);
  if (!obj) throw IoError(files.obj.string() + ": cannot create file");
  obj << "# terrascope ground mesh: x east, y up, z south (glTF axes)\nmtllib " << files.mtl.filename().string()
      << "\n";
  std::string mtl = "# terrascope ground materials\n";
  bool untextured = false;
  std::size_t vertices = 0, texture_vertices = 0;
  for (const NodeMesh& m : meshes) {
    if (m.positions_m.empty() || m.indices.empty()) continue;
    check_mesh(files.obj, m);
    const NodeTexture* texture = textures != nullptr ? textures->find(m.key) : nullptr;
    const std::string name = node_name(m.key);
    if (texture != nullptr) {
      const std::string image = "textures/" + name + std::string(file_extension(options.encoding.format));
      make_directory(dir / "textures");
      write_texture(dir / image, *texture, options.encoding);
      ++files.texture_files;
      mtl += "\nnewmtl " + name + "\nKd 1 1 1\nKs 0 0 0\nillum 1\nmap_Kd " + image + "\n";
    }
    untextured = untextured || texture == nullptr;
    obj << group_text(m, texture != nullptr ? std::string_view(name) : kUntexturedMaterial, texture != nullptr,
                      options.cell_size_m, vertices, texture_vertices);
    if (!obj) throw IoError(files.obj.string() + ": write failed (disk full?)");
    vertices += m.positions_m.size();
    if (texture != nullptr) texture_vertices += m.positions_m.size();
  }
  obj.close();
  if (!obj) throw IoError(files.obj.string() + ": write failed (disk full?)");
  if (untextured) mtl += untextured_material();
  write_file(files.mtl, mtl);
  return files;
}

}  // namespace terrascope
