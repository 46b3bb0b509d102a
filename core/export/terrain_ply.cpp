#include "core/export/terrain_ply.hpp"

#include <array>
#include <cstring>
#include <string_view>

#include "core/export/export_colors.hpp"
#include "core/export/ply_writer.hpp"

namespace terrascope {
namespace {

constexpr std::array<std::string_view, 9> kProperties = {"float x",         "float y",     "float z",
                                                         "uchar red",       "uchar green", "uchar blue",
                                                         "float intensity", "uchar class", "double time"};
constexpr std::size_t kRecordBytes = 3 * 4 + 3 + 4 + 1 + 8;

template <typename T>
char* put(char* out, T value) {
  std::memcpy(out, &value, sizeof value);
  return out + sizeof value;
}

std::array<char, kRecordBytes> pack(const ColoredVoxel& v) {
  const Rgb8 rgb = v.color_quality != 0 ? Rgb8{v.r, v.g, v.b} : uncolored_voxel_rgb(v.cls);
  std::array<char, kRecordBytes> rec{};
  char* p = rec.data();
  p = put(p, v.x_m);
  p = put(p, v.y_m);
  p = put(p, v.z_m);
  for (const std::uint8_t c : rgb) p = put(p, c);
  p = put(p, v.intensity);
  p = put(p, static_cast<std::uint8_t>(v.cls));
  put(p, static_cast<double>(v.stamp_ns) / 1e9);
  return rec;
}

}  // namespace

void write_terrain_ply(const std::filesystem::path& path, const std::vector<std::span<const ColoredVoxel>>& parts) {
  std::size_t count = 0;
  for (const auto& part : parts) count += part.size();
  BinaryPlyFile ply(path, "terrascope colored terrain voxels, ENU metres, time in seconds", count, kProperties);
  for (const auto& part : parts) {
    for (const ColoredVoxel& v : part) ply.append(pack(v));
  }
  ply.finish();
}

}  // namespace terrascope
