#include "core/export/texture_image.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <opencv2/imgcodecs.hpp>

#include "core/base/error.hpp"
#include "core/export/export_colors.hpp"

namespace terrascope {
namespace {

std::vector<std::uint8_t> encode(const cv::Mat& bgr, const char* ext, const std::vector<int>& params) {
  std::vector<std::uint8_t> bytes;
  try {
    if (bgr.empty() || !cv::imencode(ext, bgr, bytes, params)) throw Error(std::string("cannot encode as ") + ext);
  } catch (const cv::Exception& e) {
    throw Error(std::string("cannot encode as ") + ext + ": " + e.what());
  }
  return bytes;
}

}  // namespace

std::string_view mime_type(TextureImageFormat format) {
  return format == TextureImageFormat::kPng ? "image/png" : "image/jpeg";
}

std::string_view file_extension(TextureImageFormat format) {
  return format == TextureImageFormat::kPng ? ".png" : ".jpg";
}

cv::Mat texture_image(const NodeTexture& texture) {
  if (texture.texels.size() != static_cast<std::size_t>(kTextureTexels)) {
    throw Error("texture of node " + std::to_string(texture.key.x) + "_" + std::to_string(texture.key.y) + ": " +
                std::to_string(texture.texels.size()) + " texels, not " + std::to_string(kTextureTexels));
  }
  const cv::Vec3b unmapped(kUnmappedVertexRgb[2], kUnmappedVertexRgb[1], kUnmappedVertexRgb[0]);
  cv::Mat img(kTextureSide, kTextureSide, CV_8UC3);
  for (int ty = 0; ty < kTextureSide; ++ty) {
    const std::uint32_t* src = texture.texels.data() + static_cast<std::size_t>(ty) * kTextureSide;
    auto* dst = img.ptr<cv::Vec3b>(kTextureSide - 1 - ty);  // texel rows run north, image rows south
    for (int tx = 0; tx < kTextureSide; ++tx) {
      const std::uint32_t t = src[tx];
      dst[tx] = texel_quality(t) != 0 ? cv::Vec3b(texel_b(t), texel_g(t), texel_r(t)) : unmapped;
    }
  }
  return img;
}

std::vector<std::uint8_t> encode_jpeg(const cv::Mat& bgr, int quality) {
  if (quality < 1 || quality > 100) throw ConfigError("JPEG quality " + std::to_string(quality) + " outside 1-100");
  return encode(bgr, ".jpg", {cv::IMWRITE_JPEG_QUALITY, quality});
}

std::vector<std::uint8_t> encode_png(const cv::Mat& bgr) { return encode(bgr, ".png", {}); }

std::vector<std::uint8_t> encode_texture_image(const cv::Mat& bgr, const TextureEncoding& encoding) {
  return encoding.format == TextureImageFormat::kPng ? encode_png(bgr) : encode_jpeg(bgr, encoding.jpeg_quality);
}

std::array<float, 2> node_uv(NodeKey k, const Eigen::Vector3f& position_m, double cell_size_m) {
  const double side = kNodeCells * cell_size_m;
  const double u = (static_cast<double>(position_m.x()) - k.x * side) / side;
  const double v = 1.0 - (static_cast<double>(position_m.y()) - k.y * side) / side;
  return {static_cast<float>(u), static_cast<float>(v)};
}

TexelRef texel_at(double x_m, double y_m, double cell_size_m) {
  const double side = kNodeCells * cell_size_m;
  const double texel = side / kTextureSide;
  const double nx = std::floor(x_m / side), ny = std::floor(y_m / side);
  const auto index = [&](double local_m) {
    return std::clamp(static_cast<int>(std::floor(local_m / texel)), 0, kTextureSide - 1);
  };
  return {NodeKey{static_cast<std::int32_t>(nx), static_cast<std::int32_t>(ny)}, index(x_m - nx * side),
          index(y_m - ny * side)};
}

std::vector<std::uint8_t> encode_node_texture(const NodeTexture& texture, const TextureEncoding& encoding,
                                              const std::string& where) {
  try {
    return encode_texture_image(texture_image(texture), encoding);
  } catch (const ConfigError&) {
    throw;
  } catch (const Error& e) {
    throw Error(where + ": " + e.what());
  }
}

}  // namespace terrascope
