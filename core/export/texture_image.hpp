#pragma once
// The TDB's node textures (core/terrain/node_texture.hpp) as ordinary pictures for the exports (glTF,
// OBJ, the top view): BGR images laid out like a map, their encodings, and the texture
// coordinates of a world point.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "core/terrain/ground_mesh.hpp"
#include "core/terrain/node_texture.hpp"

namespace terrascope {

enum class TextureImageFormat : std::uint8_t { kJpeg, kPng };

struct TextureEncoding {
  TextureImageFormat format = TextureImageFormat::kJpeg;
  int jpeg_quality = 90;  // 1–100
};

std::string_view mime_type(TextureImageFormat format);       // "image/jpeg", "image/png"
std::string_view file_extension(TextureImageFormat format);  // ".jpg", ".png"

// The texture as an 8-bit BGR kTextureSide × kTextureSide image, north up: texel (tx, ty) is
// pixel (column tx, row kTextureSide − 1 − ty), so image row 0 is the node's north edge. A
// texel no camera saw (X = 0) is magenta (kUnmappedVertexRgb in core/export/export_colors.hpp).
cv::Mat texture_image(const NodeTexture& texture);

// Encodes a BGR image. Throws ConfigError for a JPEG quality outside 1–100 and Error when
// OpenCV cannot encode the image.
std::vector<std::uint8_t> encode_jpeg(const cv::Mat& bgr, int quality = TextureEncoding{}.jpeg_quality);
std::vector<std::uint8_t> encode_png(const cv::Mat& bgr);
std::vector<std::uint8_t> encode_texture_image(const cv::Mat& bgr, const TextureEncoding& encoding = {});
// texture_image() encoded; an encoder failure becomes an Error prefixed with `where` (the file
// being written and the node), a ConfigError (a bad quality) passes as it is.
std::vector<std::uint8_t> encode_node_texture(const NodeTexture& texture, const TextureEncoding& encoding,
                                              const std::string& where);

// The texture coordinates of a world point on node `k`'s image, glTF's convention (v = 0 at
// the image's top, i.e. the node's north edge): with side = kNodeCells · cell and (x0, y0) =
// (k.x, k.y) · side the node's south-west corner,
//   u = (x − x0)/side,  v = 1 − (y − y0)/side.
// A vertex of the strip a mesh borrows from its +x / +y neighbour lies just beyond [0, 1]:
// the exports sample with clamp-to-edge, so it shows the node's own border texels.
std::array<float, 2> node_uv(NodeKey k, const Eigen::Vector3f& position_m,
                             double cell_size_m = GroundMeshConfig{}.cell_size_m);

// The node and texel that hold the world point (x, y): node ⌊x/side⌋, texel ⌊(x − x0)/texel⌋
// (likewise y; clamped to the texture against rounding at the node's far edge).
struct TexelRef {
  NodeKey node;
  int tx = 0, ty = 0;
  std::size_t index() const { return static_cast<std::size_t>(ty) * kTextureSide + static_cast<std::size_t>(tx); }
};
TexelRef texel_at(double x_m, double y_m, double cell_size_m = GroundMeshConfig{}.cell_size_m);

}  // namespace terrascope
