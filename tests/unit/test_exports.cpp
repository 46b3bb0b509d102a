// The terrain exports: the colored PLY, the ground-mesh glTF and the top-view picture, each
// written from hand-made voxels and meshes and read back independently.

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <tiny_gltf.h>

#include "core/base/error.hpp"
#include "core/export/gltf_export.hpp"
#include "core/export/terrain_ply.hpp"
#include "core/export/top_view.hpp"

namespace terrascope {
namespace {

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("terrascope_test_exports_" + name);
}

std::string read_all(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

template <typename T>
T read_at(const std::string& bytes, std::size_t offset) {
  T value;
  std::memcpy(&value, bytes.data() + offset, sizeof value);
  return value;
}

ColoredVoxel voxel(float x, float y, float z, float intensity, std::int64_t stamp_ns, std::uint8_t r, std::uint8_t g,
                   std::uint8_t b, std::uint8_t quality, VoxelClass cls) {
  ColoredVoxel v;
  v.x_m = x, v.y_m = y, v.z_m = z, v.intensity = intensity, v.stamp_ns = stamp_ns;
  v.r = r, v.g = g, v.b = b, v.color_quality = quality, v.cls = cls;
  return v;
}

TEST(TerrainPly, WritesEveryFieldOfEveryVoxelInTheDocumentedLayout) {
  const std::vector<ColoredVoxel> first = {
      voxel(1.25F, -2.5F, 0.75F, 0.5F, 1'500'000'000, 10, 20, 30, 100, VoxelClass::kGround),
      voxel(3.0F, 4.0F, 5.5F, 0.25F, 2'250'000'000, 1, 2, 3, 0, VoxelClass::kNonground)};
  const std::vector<ColoredVoxel> second = {
      voxel(-7.0F, 0.125F, -1.0F, 1.0F, 1'700'000'000'000'000'000, 9, 9, 9, 0, VoxelClass::kGround)};
  const auto path = temp_path("terrain.ply");
  write_terrain_ply(path, {first, second});

  const std::string bytes = read_all(path);
  const std::size_t end = bytes.find("end_header\n");
  ASSERT_NE(end, std::string::npos);
  std::istringstream header(bytes.substr(0, end));
  std::vector<std::string> lines;
  for (std::string line; std::getline(header, line);) {
    if (line.rfind("comment", 0) != 0) lines.push_back(line);
  }
  const std::vector<std::string> expected = {"ply",
                                             "format binary_little_endian 1.0",
                                             "element vertex 3",
                                             "property float x",
                                             "property float y",
                                             "property float z",
                                             "property uchar red",
                                             "property uchar green",
                                             "property uchar blue",
                                             "property float intensity",
                                             "property uchar class",
                                             "property double time"};
  EXPECT_EQ(lines, expected);

  constexpr std::size_t kRecord = 4 + 4 + 4 + 1 + 1 + 1 + 4 + 1 + 8;  // 28 bytes, packed
  const std::size_t data = end + std::strlen("end_header\n");
  ASSERT_EQ(bytes.size(), data + 3 * kRecord);
  struct Expected {
    float x, y, z;
    int r, g, b;
    float intensity;
    int cls;
    double time_s;
  };
  // Uncolored voxels take their class's grey: ground 96, nonground 176.
  const Expected want[3] = {{1.25F, -2.5F, 0.75F, 10, 20, 30, 0.5F, 1, 1.5},
                            {3.0F, 4.0F, 5.5F, 176, 176, 176, 0.25F, 2, 2.25},
                            {-7.0F, 0.125F, -1.0F, 96, 96, 96, 1.0F, 1, 1.7e9}};
  for (std::size_t i = 0; i < 3; ++i) {
    SCOPED_TRACE(i);
    const std::size_t o = data + i * kRecord;
    EXPECT_EQ(read_at<float>(bytes, o + 0), want[i].x);
    EXPECT_EQ(read_at<float>(bytes, o + 4), want[i].y);
    EXPECT_EQ(read_at<float>(bytes, o + 8), want[i].z);
    EXPECT_EQ(read_at<std::uint8_t>(bytes, o + 12), want[i].r);
    EXPECT_EQ(read_at<std::uint8_t>(bytes, o + 13), want[i].g);
    EXPECT_EQ(read_at<std::uint8_t>(bytes, o + 14), want[i].b);
    EXPECT_EQ(read_at<float>(bytes, o + 15), want[i].intensity);
    EXPECT_EQ(read_at<std::uint8_t>(bytes, o + 19), want[i].cls);
    EXPECT_EQ(read_at<double>(bytes, o + 20), want[i].time_s);
  }
  std::filesystem::remove(path);
}

TEST(TerrainPly, FullDiskIsAnIoError) {
  const std::vector<ColoredVoxel> one = {voxel(0, 0, 0, 0, 0, 0, 0, 0, 0, VoxelClass::kGround)};
  EXPECT_THROW(write_terrain_ply("/dev/full", {one}), IoError);
}

TEST(TerrainPly, MissingDirectoryIsAnIoErrorNamingTheFile) {
  const std::vector<ColoredVoxel> one = {voxel(0, 0, 0, 0, 0, 0, 0, 0, 0, VoxelClass::kGround)};
  try {
    write_terrain_ply("/nonexistent-dir/terrain.ply", {one});
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/terrain.ply"), std::string::npos);
  }
}

NodeMesh mesh(NodeKey key, std::vector<Eigen::Vector3f> positions, std::vector<std::array<std::uint8_t, 4>> colors,
              std::vector<std::uint32_t> indices) {
  NodeMesh m;
  m.key = key;
  m.positions_m = std::move(positions);
  m.colors = std::move(colors);
  m.indices = std::move(indices);
  return m;
}

template <typename T>
std::vector<T> accessor_values(const tinygltf::Model& model, int index) {
  const tinygltf::Accessor& a = model.accessors.at(static_cast<std::size_t>(index));
  const tinygltf::BufferView& view = model.bufferViews.at(static_cast<std::size_t>(a.bufferView));
  const std::vector<unsigned char>& data = model.buffers.at(static_cast<std::size_t>(view.buffer)).data;
  const std::size_t per_element = a.type == TINYGLTF_TYPE_VEC3 ? 3 : 1;
  std::vector<T> out(a.count * per_element);
  EXPECT_TRUE(view.byteStride == 0 || view.byteStride == per_element * sizeof(T));
  std::memcpy(out.data(), data.data() + view.byteOffset + a.byteOffset, out.size() * sizeof(T));
  return out;
}

TEST(GroundGlb, RoundTripsMeshesAxesAndColorsThroughTinygltf) {
  // A triangle in node (0, 0) and a square in node (-1, 2); an empty node is skipped.
  const std::vector<NodeMesh> meshes = {
      mesh({0, 0}, {{0, 0, 1}, {1, 0, 1}, {0, 2, 3}}, {{255, 0, 0, 255}, {128, 128, 128, 255}, {9, 9, 9, 0}},
           {0, 1, 2}),
      mesh({5, 5}, {}, {}, {}),
      mesh({-1, 2}, {{-12.8F, 25.6F, 0}, {-6.4F, 25.6F, 0}, {-6.4F, 32, 0.5F}, {-12.8F, 32, 0.5F}},
           {{0, 0, 0, 255}, {0, 0, 0, 255}, {0, 0, 0, 255}, {0, 0, 0, 255}}, {0, 1, 2, 0, 2, 3})};
  const auto path = temp_path("ground.glb");
  write_ground_glb(path, meshes);
  EXPECT_EQ(read_all(path).substr(0, 4), "glTF");

  tinygltf::TinyGLTF loader;
  tinygltf::Model model;
  std::string err, warn;
  ASSERT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, path.string())) << err;
  ASSERT_EQ(model.meshes.size(), 2U);
  ASSERT_EQ(model.nodes.size(), 2U);
  EXPECT_EQ(model.nodes[0].name, "node_0_0");
  EXPECT_EQ(model.nodes[1].name, "node_-1_2");
  EXPECT_EQ(model.buffers.size(), 1U);

  const std::size_t vertices[2] = {3, 4}, indices[2] = {3, 6};
  for (std::size_t m = 0; m < 2; ++m) {
    const tinygltf::Primitive& prim = model.meshes[m].primitives.at(0);
    EXPECT_EQ(prim.mode, TINYGLTF_MODE_TRIANGLES);
    EXPECT_EQ(model.accessors.at(static_cast<std::size_t>(prim.attributes.at("POSITION"))).count, vertices[m]);
    EXPECT_EQ(model.accessors.at(static_cast<std::size_t>(prim.attributes.at("COLOR_0"))).count, vertices[m]);
    const tinygltf::Accessor& idx = model.accessors.at(static_cast<std::size_t>(prim.indices));
    EXPECT_EQ(idx.count, indices[m]);
    EXPECT_EQ(idx.componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
  }

  // glTF (x, y, z) = ENU (e, u, -n): the triangle spans e 0..1, u 1..3, n 0..2.
  const tinygltf::Primitive& tri = model.meshes[0].primitives[0];
  const tinygltf::Accessor& pos = model.accessors.at(static_cast<std::size_t>(tri.attributes.at("POSITION")));
  EXPECT_EQ(pos.minValues, (std::vector<double>{0, 1, -2}));
  EXPECT_EQ(pos.maxValues, (std::vector<double>{1, 3, 0}));
  const std::vector<float> xyz = accessor_values<float>(model, tri.attributes.at("POSITION"));
  EXPECT_EQ((std::vector<float>(xyz.begin() + 6, xyz.end())), (std::vector<float>{0, 3, -2}));  // ENU (0, 2, 3)
  EXPECT_EQ(accessor_values<std::uint32_t>(model, tri.indices), (std::vector<std::uint32_t>{0, 1, 2}));

  // Linear colors: sRGB 255 -> 1, 128 -> ((128/255 + 0.055) / 1.055)^2.4 = 0.21586; unmapped -> magenta.
  const std::vector<float> rgb = accessor_values<float>(model, tri.attributes.at("COLOR_0"));
  const std::vector<float> want = {1, 0, 0, 0.21586F, 0.21586F, 0.21586F, 1, 0, 1};
  ASSERT_EQ(rgb.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(rgb[i], want[i], 1e-4) << i;
  std::filesystem::remove(path);
}

TEST(GroundGlb, MissingDirectoryOrFullDiskIsAnIoError) {
  const std::vector<NodeMesh> meshes = {mesh({0, 0}, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{}, {}, {}}, {0, 1, 2})};
  EXPECT_THROW(write_ground_glb("/dev/full", meshes), IoError);
  try {
    write_ground_glb("/nonexistent-dir/ground.glb", meshes);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/ground.glb"), std::string::npos);
  }
}

TEST(GroundGlb, IndexOutOfRangeIsAnError) {
  const std::vector<NodeMesh> meshes = {mesh({0, 0}, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{}, {}, {}}, {0, 1, 3})};
  EXPECT_THROW(write_ground_glb(temp_path("bad.glb"), meshes), Error);
}

// A flat 10 m × 10 m square from (0, 0) to (10, 10), all vertices of one color (or unmapped).
NodeMesh square(std::array<std::uint8_t, 4> rgba) {
  return mesh({0, 0}, {{0, 0, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}}, {rgba, rgba, rgba, rgba}, {0, 1, 2, 0, 2, 3});
}

cv::Vec3b pixel(const cv::Mat& img, int col, int row) { return img.at<cv::Vec3b>(row, col); }

TEST(TopView, DrawsGroundColorAVoxelNorthUpAndBackground) {
  const std::vector<NodeMesh> ground = {square({30, 160, 60, 255})};
  const std::vector<ColoredVoxel> red = {voxel(7.05F, 2.05F, 1.0F, 0, 0, 255, 0, 0, 200, VoxelClass::kNonground)};
  const cv::Mat img = render_top_view(ground, {red}, {});  // 10 px/m

  // 10 m at 10 px/m plus a 24 px margin on each side.
  ASSERT_EQ(img.cols, 148);
  ASSERT_EQ(img.rows, 148);
  ASSERT_EQ(img.type(), CV_8UC3);
  EXPECT_EQ(pixel(img, 74, 74), cv::Vec3b(60, 160, 30));  // (5, 5): the ground's color, BGR
  // (7.05, 2.05): column 24 + 70.5, row 24 + (10 - 2.05) * 10 = 103.5, i.e. pixel (94, 103).
  EXPECT_EQ(pixel(img, 94, 103), cv::Vec3b(0, 0, 255));
  EXPECT_EQ(pixel(img, 94, 44), cv::Vec3b(60, 160, 30));  // where a south-up image would put it
  EXPECT_EQ(pixel(img, 5, 5), cv::Vec3b(40, 40, 40));     // the margin: background
  EXPECT_EQ(pixel(img, 140, 74), cv::Vec3b(40, 40, 40));  // east of the square
}

TEST(TopView, UnmappedGroundIsMagentaAndVoxelsCanBeLeftOut) {
  const std::vector<NodeMesh> ground = {square({1, 2, 3, 0})};
  const std::vector<ColoredVoxel> red = {voxel(7.05F, 2.05F, 1.0F, 0, 0, 255, 0, 0, 200, VoxelClass::kNonground)};
  TopViewOptions options;
  options.draw_voxels = false;
  const cv::Mat img = render_top_view(ground, {red}, options);
  EXPECT_EQ(pixel(img, 74, 74), cv::Vec3b(255, 0, 255));
  EXPECT_EQ(pixel(img, 94, 103), cv::Vec3b(255, 0, 255));
}

TEST(TopView, LargeAreaIsScaledDownToTheMaximumSide) {
  NodeMesh big = square({30, 160, 60, 255});
  for (Eigen::Vector3f& p : big.positions_m) p *= 100.0F;  // 1 km: 10 000 px at 10 px/m
  TopViewOptions options;
  options.max_side_px = 512;  // 464 px of content, 0.464 px/m
  const cv::Mat img = render_top_view(std::vector<NodeMesh>{big}, {}, options);
  EXPECT_EQ(img.cols, 512);
  EXPECT_EQ(img.rows, 512);
  EXPECT_EQ(pixel(img, 256, 256), cv::Vec3b(60, 160, 30));
  EXPECT_EQ(pixel(img, 24 + 463, 24), cv::Vec3b(60, 160, 30));  // the north-east corner is still drawn
}

TEST(TopView, PngWritesAndAnUnwritablePathIsAnIoError) {
  const cv::Mat img(4, 6, CV_8UC3, cv::Scalar(1, 2, 3));
  const auto path = temp_path("top.png");
  write_top_view_png(path, img);
  EXPECT_EQ(read_all(path).substr(1, 3), "PNG");
  std::filesystem::remove(path);
  EXPECT_THROW(write_top_view_png("/nonexistent-dir/top.png", img), IoError);
  EXPECT_THROW(write_top_view_png("/dev/full", img), IoError);
}

}  // namespace
}  // namespace terrascope
