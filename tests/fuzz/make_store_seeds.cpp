// Writes the seed corpora of fuzz_store_blob and fuzz_map_file with the store's own encoders and
// writer (nothing copied from a real map): make_store_seeds tests/fuzz/corpus
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <vector>

#include "core/store/map_store.hpp"
#include "core/store/store_codec.hpp"

namespace {

namespace fs = std::filesystem;
using namespace terrascope;

void write(const fs::path& p, std::uint8_t kind, std::span<const std::uint8_t> prefix, const Blob& blob) {
  std::ofstream out(p, std::ios::binary);
  out.put(static_cast<char>(kind));
  out.write(reinterpret_cast<const char*>(prefix.data()), static_cast<std::streamsize>(prefix.size()));
  out.write(reinterpret_cast<const char*>(blob.data()), static_cast<std::streamsize>(blob.size()));
}

std::vector<ColoredVoxel> some_voxels(int n, std::int64_t stamp_ns) {
  std::vector<ColoredVoxel> out;
  for (int i = 0; i < n; ++i) {
    ColoredVoxel v;
    v.key = {i % 7, i / 7, i % 3};
    v.x_m = 0.1F * static_cast<float>(v.key.x), v.y_m = 0.1F * static_cast<float>(v.key.y), v.z_m = 0.1F * static_cast<float>(v.key.z);
    v.stamp_ns = stamp_ns + i;
    v.r = static_cast<std::uint8_t>(40 * i), v.g = 90, v.b = 200, v.color_quality = i % 2 ? 180 : 0;
    v.cls = i % 3 ? VoxelClass::kGround : VoxelClass::kNonground;
    out.push_back(v);
  }
  return out;
}

std::vector<std::uint32_t> a_texture() {
  std::vector<std::uint32_t> t(kTextureTexels, 0U);
  for (int i = 0; i < kTextureTexels; i += 97) t[static_cast<std::size_t>(i)] = 0xC8'40'80'20U + static_cast<std::uint32_t>(i % 13);
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_store_seeds CORPUS_DIR\n");
    return 2;
  }
  const fs::path root(argv[1]);
  fs::create_directories(root / "store_blob");
  fs::create_directories(root / "map_file");
  const std::vector<ColoredVoxel> voxels = some_voxels(12, 1'000'000'000);
  const std::uint8_t count[4] = {12, 0, 0, 0};
  write(root / "store_blob" / "voxels", 0, count, encode_voxels(voxels));
  GroundNode node(NodeKey{0, 0});
  for (int i = 0; i < kNodeCellCount; i += 5) {
    node.color_quality[static_cast<std::size_t>(i)] = 150;
    node.rgb[static_cast<std::size_t>(i)] = {10, 200, 30};
  }
  write(root / "store_blob" / "colors", 1, {}, encode_node_colors(node));
  write(root / "store_blob" / "texture_zstd", 2, {}, encode_texture(a_texture(), TextureCodec::kZstd));
  write(root / "store_blob" / "texture_png", 3, {}, encode_texture(a_texture(), TextureCodec::kPng));

  // A small map: two batches, a texture, node colors, closed cleanly (one self-contained file).
  const fs::path map = root / "map_file" / "small.terrain";
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(map.string() + suffix);
  {
    MapStore store(map, MapOpen::kWrite);
    store.set_meta("textures", "on");
    store.begin_session("make_store_seeds");
    for (std::int64_t i = 0; i < 2; ++i) {
      StoreBatch b;
      b.index = i;
      b.stamp_ns = (1 + i) * 1'000'000'000;
      Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
      T.translation() = Eigen::Vector3d(static_cast<double>(i), 2.0, 1.5);
      b.T_world_lidar = T;
      if (i == 0) b.anchor = Geodetic{49.0, 8.4, 114.0};
      b.voxels = some_voxels(12, b.stamp_ns);
      for (ColoredVoxel& v : b.voxels) v.key.z += static_cast<std::int32_t>(10 * i);
      if (i == 0) b.new_nodes = {NodeKey{0, 0}};
      b.node_colors.push_back({NodeKey{0, 0}, encode_node_colors(node), b.stamp_ns});
      b.textures.push_back({NodeKey{0, 0}, b.stamp_ns, static_cast<std::uint64_t>(i + 1),
                            std::make_shared<const std::vector<std::uint32_t>>(a_texture())});
      store.write(b);
    }
  }
  std::printf("wrote %s and %s\n", (root / "store_blob").c_str(), map.c_str());
  return 0;
}
