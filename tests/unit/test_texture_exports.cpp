// The texture-mesh exports: node textures as images, the textured glb, OBJ + MTL and the
// textured top view, each written from a hand-made MDB and TDB and read back independently.
//
// The scene: node (0, 0) fully measured (cells x 0..127, y 0..127) plus four columns of node
// (1, 0) (cells x 128..131), flat at z = 0. Node (0, 0) has a texture of four quadrants, a
// 40 × 40 texel block of it unmapped; node (1, 0) has none, only vertex colors.

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <tiny_gltf.h>

#include "core/base/error.hpp"
#include "core/export/gltf_export.hpp"
#include "core/export/obj_export.hpp"
#include "core/export/texture_image.hpp"
#include "core/export/top_view.hpp"

namespace terrascope {
namespace {

constexpr double kTexel_m = 0.025;  // 0.1 m cells, 4 × 4 texels each
const cv::Vec3b kMagentaBgr(255, 0, 255);
const cv::Vec3b kNode1Bgr(30, 200, 10);  // node (1, 0)'s vertex color, RGB (10, 200, 30)

// The texel pattern of node (0, 0), BGR; nothing where unmapped (tx 100..139, ty 300..339,
// i.e. world x 2.5..3.5 m, y 7.5..8.5 m, in the north-west quadrant).
std::optional<cv::Vec3b> pattern_bgr(int tx, int ty) {
  if (tx >= 100 && tx < 140 && ty >= 300 && ty < 340) return std::nullopt;
  const bool east = tx >= 256, north = ty >= 256;
  if (!north) return east ? cv::Vec3b(0, 255, 0) : cv::Vec3b(0, 0, 255);  // south: east green, west red
  return east ? cv::Vec3b(0, 255, 255) : cv::Vec3b(255, 0, 0);            // north: east yellow, west blue
}

// The pattern at a world point of node (0, 0): the texel ⌊x / texel⌋, worked out here, not
// by the code under test.
std::optional<cv::Vec3b> pattern_at(double x_m, double y_m) {
  return pattern_bgr(std::min(511, static_cast<int>(x_m / kTexel_m)), std::min(511, static_cast<int>(y_m / kTexel_m)));
}

ColoredVoxel ground_voxel(std::int32_t cx, std::int32_t cy) {
  ColoredVoxel v;
  v.key = {cx, cy, 0};
  v.x_m = static_cast<float>((cx + 0.5) * 0.1);
  v.y_m = static_cast<float>((cy + 0.5) * 0.1);
  v.cls = VoxelClass::kGround;
  return v;
}

struct Scene {
  std::vector<NodeMesh> meshes;
  TextureDatabase tdb;
};

Scene make_scene() {
  GroundMesh mdb;
  for (int cy = 0; cy < 128; ++cy) {
    for (int cx = 0; cx < 132; ++cx) {
      mdb.add(ground_voxel(cx, cy));
      if (cx >= 128) mdb.offer_color({cx, cy}, {10, 200, 30}, 100);
    }
  }
  Scene s;
  s.meshes = {mdb.build_mesh({0, 0}), mdb.build_mesh({1, 0})};
  NodeTexture& t = s.tdb.get_or_create({0, 0});
  for (int ty = 0; ty < kTextureSide; ++ty) {
    for (int tx = 0; tx < kTextureSide; ++tx) {
      const std::optional<cv::Vec3b> c = pattern_bgr(tx, ty);
      if (c) t.texels[static_cast<std::size_t>(ty * kTextureSide + tx)] = pack_texel(50, (*c)[2], (*c)[1], (*c)[0]);
    }
  }
  return s;
}

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("terrascope_test_texture_exports_" + name);
}

TEST(TextureImage, IsNorthUpWithUnmappedTexelsMagenta) {
  const Scene s = make_scene();
  const cv::Mat img = texture_image(*s.tdb.find({0, 0}));
  ASSERT_EQ(img.rows, 512);
  ASSERT_EQ(img.cols, 512);
  ASSERT_EQ(img.type(), CV_8UC3);
  EXPECT_EQ(img.at<cv::Vec3b>(511, 0), cv::Vec3b(0, 0, 255));    // bottom-left: texel (0, 0), south-west, red
  EXPECT_EQ(img.at<cv::Vec3b>(0, 0), cv::Vec3b(255, 0, 0));      // top-left: texel (0, 511), north-west, blue
  EXPECT_EQ(img.at<cv::Vec3b>(0, 511), cv::Vec3b(0, 255, 255));  // top-right: north-east, yellow
  EXPECT_EQ(img.at<cv::Vec3b>(511 - 300, 100), kMagentaBgr);     // texel (100, 300): unmapped
  EXPECT_EQ(img.at<cv::Vec3b>(511 - 299, 100), cv::Vec3b(255, 0, 0));
}

TEST(TextureImage, EncodesJpegAndPngAndRejectsABadQuality) {
  const Scene s = make_scene();
  const cv::Mat img = texture_image(*s.tdb.find({0, 0}));
  const std::vector<std::uint8_t> png = encode_png(img), jpeg = encode_jpeg(img);
  const cv::Mat back = cv::imdecode(png, cv::IMREAD_COLOR);
  EXPECT_EQ(cv::norm(back, img, cv::NORM_INF), 0.0);  // PNG is lossless
  EXPECT_EQ(cv::imdecode(jpeg, cv::IMREAD_COLOR).size(), img.size());
  EXPECT_EQ(jpeg.at(0), 0xFF);
  EXPECT_EQ(jpeg.at(1), 0xD8);  // the JPEG start-of-image marker
  EXPECT_THROW(encode_jpeg(img, 0), ConfigError);
  EXPECT_THROW(encode_jpeg(img, 101), ConfigError);
}

TEST(TextureImage, TexelAtFindsTheNodeByFlooringAndTheTexelInside) {
  const TexelRef a = texel_at(3.01, 8.01);
  EXPECT_EQ(a.node, (NodeKey{0, 0}));
  EXPECT_EQ(a.tx, 120);
  EXPECT_EQ(a.ty, 320);
  const TexelRef b = texel_at(-0.01, 12.81);  // just west of x = 0, just north of y = 12.8
  EXPECT_EQ(b.node, (NodeKey{-1, 1}));
  EXPECT_EQ(b.tx, 511);
  EXPECT_EQ(b.ty, 0);
}

// ---- glb ----

template <typename T>
std::vector<T> accessor_values(const tinygltf::Model& model, int index, std::size_t per_element) {
  const tinygltf::Accessor& a = model.accessors.at(static_cast<std::size_t>(index));
  const tinygltf::BufferView& view = model.bufferViews.at(static_cast<std::size_t>(a.bufferView));
  const std::vector<unsigned char>& data = model.buffers.at(static_cast<std::size_t>(view.buffer)).data;
  std::vector<T> out(a.count * per_element);
  std::memcpy(out.data(), data.data() + view.byteOffset + a.byteOffset, out.size() * sizeof(T));
  return out;
}

bool keep_images_encoded(tinygltf::Image*, const int, std::string*, std::string*, int, int, const unsigned char*, int,
                         void*) {
  return true;
}

// Reads a glb back; the images are decoded by the test itself (cv::imdecode), not by tinygltf.
tinygltf::Model load_glb(const std::filesystem::path& path) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(keep_images_encoded, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  EXPECT_TRUE(loader.LoadBinaryFromFile(&model, &err, &warn, path.string())) << err;
  return model;
}

cv::Mat decode_image(const tinygltf::Model& model, int image) {
  const tinygltf::Image& im = model.images.at(static_cast<std::size_t>(image));
  const tinygltf::BufferView& view = model.bufferViews.at(static_cast<std::size_t>(im.bufferView));
  const std::vector<unsigned char>& data = model.buffers.at(0).data;
  const std::vector<unsigned char> bytes(data.begin() + static_cast<std::ptrdiff_t>(view.byteOffset),
                                         data.begin() + static_cast<std::ptrdiff_t>(view.byteOffset + view.byteLength));
  return cv::imdecode(bytes, cv::IMREAD_COLOR);
}

int channel_distance(cv::Vec3b a, cv::Vec3b b) {
  int d = 0;
  for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int{a[c]} - int{b[c]}));
  return d;
}

// Whether the pattern changes within `r` pixels of image pixel (col, row): the corners of that
// square differ, as every region of the pattern is wider than the square.
bool near_pattern_edge(int col, int row, int r) {
  const auto px = [](int c, int w) { return pattern_bgr(std::clamp(c, 0, 511), 511 - std::clamp(w, 0, 511)); };
  const std::optional<cv::Vec3b> centre = px(col, row);
  return px(col - r, row - r) != centre || px(col + r, row - r) != centre || px(col - r, row + r) != centre ||
         px(col + r, row + r) != centre;
}

// Checks the decoded texture of node (0, 0) at every vertex: the pixel its UV names (u, v
// times 512, clamped to the edge as the sampler does) shows the texel at the vertex's world
// position. A vertex (a cell centre) lies on a texel corner, so the two may be neighbouring
// texels of the same cell: the pattern is uniform over each cell. JPEG smears across the
// pattern's edges: with a `tolerance`, vertices within 12 px of one are left out.
void check_vertices_sample_their_texel(const tinygltf::Model& model, const cv::Mat& img, int tolerance) {
  const tinygltf::Primitive& prim = model.meshes.at(0).primitives.at(0);
  const std::vector<float> xyz = accessor_values<float>(model, prim.attributes.at("POSITION"), 3);
  const std::vector<float> uv = accessor_values<float>(model, prim.attributes.at("TEXCOORD_0"), 2);
  ASSERT_EQ(uv.size() / 2, xyz.size() / 3);
  int magenta = 0, beyond_u = 0;
  for (std::size_t i = 0; i < uv.size() / 2; ++i) {
    const double x = xyz[3 * i], y = -xyz[3 * i + 2];  // glTF (e, u, −n)
    EXPECT_NEAR(uv[2 * i], x / 12.8, 1e-6);
    EXPECT_NEAR(uv[2 * i + 1], 1.0 - y / 12.8, 1e-6);
    beyond_u += uv[2 * i] > 1.0F;
    const int col = std::clamp(static_cast<int>(uv[2 * i] * 512), 0, 511);
    const int row = std::clamp(static_cast<int>(uv[2 * i + 1] * 512), 0, 511);
    const std::optional<cv::Vec3b> want = pattern_at(std::min(x, 12.79), y);
    const cv::Vec3b got = img.at<cv::Vec3b>(row, col);
    if (tolerance > 0 && near_pattern_edge(col, row, 12)) continue;
    magenta += !want;
    ASSERT_LE(channel_distance(got, want.value_or(kMagentaBgr)), tolerance)
        << "vertex " << i << " at (" << x << ", " << y << ") pixel (" << col << ", " << row << ")";
  }
  EXPECT_GT(magenta, 0);
  EXPECT_EQ(beyond_u, 128);  // the strip borrowed from node (1, 0): 128 vertices at x = 12.85
}

TEST(TexturedGlb, EachTexturedNodeHasItsPngImageAndUvsThatPointAtItsTexels) {
  const Scene s = make_scene();
  const auto path = temp_path("ground.glb");
  GlbOptions options;
  options.encoding.format = TextureImageFormat::kPng;
  write_ground_glb(path, s.meshes, &s.tdb, options);
  const tinygltf::Model model = load_glb(path);
  ASSERT_EQ(model.meshes.size(), 2U);
  ASSERT_EQ(model.images.size(), 1U);  // node (1, 0) has no texture
  EXPECT_EQ(model.images[0].mimeType, "image/png");

  // Node (0, 0): material → baseColorTexture → texture → (sampler, image); no COLOR_0.
  const tinygltf::Primitive& textured = model.meshes[0].primitives.at(0);
  EXPECT_EQ(textured.attributes.count("COLOR_0"), 0U);
  const tinygltf::Material& mat = model.materials.at(static_cast<std::size_t>(textured.material));
  EXPECT_EQ(mat.name, "node_0_0");
  const tinygltf::Texture& tex =
      model.textures.at(static_cast<std::size_t>(mat.pbrMetallicRoughness.baseColorTexture.index));
  EXPECT_EQ(tex.source, 0);
  const tinygltf::Sampler& sampler = model.samplers.at(static_cast<std::size_t>(tex.sampler));
  EXPECT_EQ(sampler.wrapS, TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE);
  EXPECT_EQ(sampler.wrapT, TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE);
  EXPECT_EQ(sampler.magFilter, TINYGLTF_TEXTURE_FILTER_LINEAR);

  const cv::Mat img = decode_image(model, 0);
  ASSERT_EQ(img.rows, 512);
  ASSERT_EQ(img.cols, 512);
  check_vertices_sample_their_texel(model, img, 0);

  // Node (1, 0) keeps its vertex colors and the shared material.
  const tinygltf::Primitive& colored = model.meshes[1].primitives.at(0);
  EXPECT_EQ(colored.material, 0);
  EXPECT_EQ(colored.attributes.count("TEXCOORD_0"), 0U);
  ASSERT_EQ(colored.attributes.count("COLOR_0"), 1U);
  const std::vector<float> rgb = accessor_values<float>(model, colored.attributes.at("COLOR_0"), 3);
  EXPECT_NEAR(rgb.at(1), 0.57758F, 1e-4);  // sRGB 200 → linear ((200/255 + 0.055)/1.055)^2.4
  std::filesystem::remove(path);
}

TEST(TexturedGlb, JpegTexturesMatchWithinTheirLossAndBufferViewsStayAligned) {
  const Scene s = make_scene();
  const auto path = temp_path("ground_jpeg.glb");
  write_ground_glb(path, s.meshes, &s.tdb);  // JPEG, quality 90 by default
  const tinygltf::Model model = load_glb(path);
  ASSERT_EQ(model.images.size(), 1U);
  EXPECT_EQ(model.images[0].mimeType, "image/jpeg");
  for (const tinygltf::Accessor& a : model.accessors) {
    EXPECT_EQ(model.bufferViews.at(static_cast<std::size_t>(a.bufferView)).byteOffset % 4, 0U);
  }
  const cv::Mat img = decode_image(model, 0);
  ASSERT_EQ(img.size(), cv::Size(512, 512));
  check_vertices_sample_their_texel(model, img, 12);
  std::filesystem::remove(path);
}

TEST(TexturedGlb, WithoutTexturesItIsTheVertexColorExport) {
  const Scene s = make_scene();
  const auto path = temp_path("ground_plain.glb");
  const TextureDatabase empty;
  write_ground_glb(path, s.meshes, &empty);
  const tinygltf::Model model = load_glb(path);
  EXPECT_TRUE(model.images.empty());
  EXPECT_EQ(model.materials.size(), 1U);
  for (const tinygltf::Mesh& m : model.meshes) EXPECT_EQ(m.primitives.at(0).attributes.count("COLOR_0"), 1U);
  std::filesystem::remove(path);
}

// ---- OBJ ----

struct ObjCounts {
  std::size_t v = 0, vt = 0, f = 0, f_textured = 0, groups = 0;
  std::vector<std::string> lines;
};

ObjCounts read_obj(const std::filesystem::path& path) {
  ObjCounts c;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    c.lines.push_back(line);
    const std::string tag = line.substr(0, line.find(' '));
    c.v += tag == "v";
    c.vt += tag == "vt";
    c.f += tag == "f";
    c.f_textured += tag == "f" && line.find('/') != std::string::npos;
    c.groups += tag == "o";
  }
  return c;
}

TEST(ObjExport, WritesGroupsUvsAndTextureFilesTheMtlNames) {
  const Scene s = make_scene();
  const auto dir = temp_path("obj");
  std::filesystem::remove_all(dir);
  ObjOptions options;
  options.encoding.format = TextureImageFormat::kPng;
  const ObjFiles files = write_ground_obj(dir, s.meshes, &s.tdb, options);
  EXPECT_EQ(files.obj, dir / "ground.obj");
  EXPECT_EQ(files.mtl, dir / "ground.mtl");
  EXPECT_EQ(files.texture_files, 1U);

  const NodeMesh& m0 = s.meshes[0];
  const NodeMesh& m1 = s.meshes[1];
  const ObjCounts c = read_obj(files.obj);
  EXPECT_EQ(c.groups, 2U);
  EXPECT_EQ(c.v, m0.positions_m.size() + m1.positions_m.size());
  EXPECT_EQ(c.vt, m0.positions_m.size());
  EXPECT_EQ(c.f, (m0.indices.size() + m1.indices.size()) / 3);
  EXPECT_EQ(c.f_textured, m0.indices.size() / 3);
  EXPECT_EQ(c.lines.at(1), "mtllib ground.mtl");
  EXPECT_EQ(c.lines.at(2), "o node_0_0");
  EXPECT_EQ(c.lines.at(3), "usemtl node_0_0");

  // The first vertex, cell (0, 0) at ENU (0.05, 0.05, 0): v (e, u, −n), vt (x/12.8, y/12.8).
  std::istringstream v(c.lines.at(4)), vt(c.lines.at(4 + m0.positions_m.size()));
  std::string tag;
  float x = 0, y = 0, z = 0, tu = 0, tv = 0;
  v >> tag >> x >> y >> z;
  EXPECT_EQ(tag, "v");
  EXPECT_FLOAT_EQ(x, m0.positions_m[0].x());
  EXPECT_FLOAT_EQ(y, m0.positions_m[0].z());
  EXPECT_FLOAT_EQ(z, -m0.positions_m[0].y());
  vt >> tag >> tu >> tv;
  EXPECT_EQ(tag, "vt");
  EXPECT_NEAR(tu, 0.05 / 12.8, 1e-6);
  EXPECT_NEAR(tv, 0.05 / 12.8, 1e-6);
  // The first face: the mesh's first triangle, 1-based, v and vt alike.
  const std::string f = "f " + std::to_string(m0.indices[0] + 1) + "/" + std::to_string(m0.indices[0] + 1) + " " +
                        std::to_string(m0.indices[1] + 1) + "/" + std::to_string(m0.indices[1] + 1) + " " +
                        std::to_string(m0.indices[2] + 1) + "/" + std::to_string(m0.indices[2] + 1);
  EXPECT_EQ(c.lines.at(4 + 2 * m0.positions_m.size()), f);

  // The MTL: node (0, 0) textured by a file that decodes to the texture, node (1, 0) grey.
  std::ifstream mtl(files.mtl);
  std::vector<std::string> maps;
  bool untextured = false;
  for (std::string line; std::getline(mtl, line);) {
    if (line.rfind("map_Kd ", 0) == 0) maps.push_back(line.substr(7));
    untextured = untextured || line == "newmtl untextured";
  }
  EXPECT_TRUE(untextured);
  ASSERT_EQ(maps, (std::vector<std::string>{"textures/node_0_0.png"}));
  const cv::Mat img = cv::imread((dir / maps[0]).string(), cv::IMREAD_COLOR);
  ASSERT_EQ(img.size(), cv::Size(512, 512));
  EXPECT_EQ(cv::norm(img, texture_image(*s.tdb.find({0, 0})), cv::NORM_INF), 0.0);
  std::filesystem::remove_all(dir);
}

TEST(ObjExport, UnwritablePlacesAreIoErrorsNamingThem) {
  const Scene s = make_scene();
  try {
    write_ground_obj("/nonexistent-dir/ground.obj", s.meshes, &s.tdb);
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/ground.obj"), std::string::npos);
  }
  try {
    write_ground_obj("/dev/null/terrain", s.meshes, &s.tdb);  // a folder below a file
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/null/terrain"), std::string::npos);
  }
}

// ---- top view ----

TEST(TopView, WithTexturesGroundPixelsShowTheTexelUnderThem) {
  const Scene s = make_scene();
  TopViewOptions options;  // 10 px/m
  options.textures = &s.tdb;
  const cv::Mat img = render_top_view(s.meshes, {}, options);
  // Vertices span x 0.05..13.15, y 0.05..12.75: pixel (c, r) has its centre at world
  // x = 0.05 + (c + 0.5 − 24)/10, y = 12.75 − (r + 0.5 − 24)/10.
  const auto at = [&](double x, double y) {
    return img.at<cv::Vec3b>(static_cast<int>(24 + (12.75 - y) * 10), static_cast<int>(24 + (x - 0.05) * 10));
  };
  EXPECT_EQ(at(3.0, 3.0), cv::Vec3b(0, 0, 255));              // south-west: red
  EXPECT_EQ(at(10.0, 3.0), cv::Vec3b(0, 255, 0));             // south-east: green
  EXPECT_EQ(at(10.0, 10.0), cv::Vec3b(0, 255, 255));          // north-east: yellow
  EXPECT_EQ(at(5.0, 10.0), cv::Vec3b(255, 0, 0));             // north-west: blue
  EXPECT_EQ(at(3.0, 8.0), kMagentaBgr);                       // the unmapped block
  EXPECT_EQ(at(12.7, 3.0), cv::Vec3b(0, 255, 0));             // the strip, west of x = 12.8: node (0, 0)
  EXPECT_EQ(at(12.9, 3.0), kMagentaBgr);                      // node (1, 0): no texture, whatever its vertex colors
  EXPECT_EQ(img.at<cv::Vec3b>(5, 5), cv::Vec3b(40, 40, 40));  // the margin stays background

  options.textures = nullptr;  // the vertex colors again: node (0, 0) has none, node (1, 0) green
  const cv::Mat plain = render_top_view(s.meshes, {}, options);
  EXPECT_EQ(plain.at<cv::Vec3b>(static_cast<int>(24 + 9.75 * 10), static_cast<int>(24 + 2.95 * 10)), kMagentaBgr);
  EXPECT_EQ(plain.at<cv::Vec3b>(static_cast<int>(24 + 9.75 * 10), static_cast<int>(24 + 12.95 * 10)), kNode1Bgr);
}

}  // namespace
}  // namespace terrascope
