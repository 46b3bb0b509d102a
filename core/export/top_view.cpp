#include "core/export/top_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <optional>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/base/error.hpp"
#include "core/export/export_colors.hpp"
#include "core/export/texture_image.hpp"

namespace terrascope {
namespace {

struct Box {
  double x_min = std::numeric_limits<double>::infinity(), y_min = x_min;
  double x_max = -x_min, y_max = -x_min;
  void add(double x, double y) {
    x_min = std::min(x_min, x), x_max = std::max(x_max, x);
    y_min = std::min(y_min, y), y_max = std::max(y_max, y);
  }
  bool empty() const { return x_min > x_max; }
};

// World (x, y) to continuous pixel coordinates, north up.
struct PixelFrame {
  double x_min = 0, y_max = 0, scale = 1;
  cv::Point2d to_px(double x, double y) const {
    return {kTopViewMarginPx + (x - x_min) * scale, kTopViewMarginPx + (y_max - y) * scale};
  }
  cv::Point2d to_world(cv::Point2d px) const {
    return {x_min + (px.x - kTopViewMarginPx) / scale, y_max - (px.y - kTopViewMarginPx) / scale};
  }
};

cv::Vec3b bgr_of(const Rgb8& rgb) { return {rgb[2], rgb[1], rgb[0]}; }

// The texel that holds a world point, magenta where unmapped or in a node without a texture.
// Remembers the last node: neighbouring pixels almost always share it.
class TexelLookup {
 public:
  TexelLookup(const TextureDatabase& db, double cell_size_m) : db_(db), cell_size_m_(cell_size_m) {}
  cv::Vec3b operator()(cv::Point2d world) {
    const TexelRef ref = texel_at(world.x, world.y, cell_size_m_);
    if (!cached_ || ref.node != node_) {
      const NodeTexture* t = db_.find(ref.node);
      texture_ = t != nullptr && t->texels.size() == static_cast<std::size_t>(kTextureTexels) ? t : nullptr;
      node_ = ref.node, cached_ = true;
    }
    const std::uint32_t t = texture_ != nullptr ? texture_->texels[ref.index()] : 0U;
    return texel_quality(t) != 0 ? cv::Vec3b(texel_b(t), texel_g(t), texel_r(t)) : bgr_of(kUnmappedVertexRgb);
  }

 private:
  const TextureDatabase& db_;
  double cell_size_m_;
  NodeKey node_;
  const NodeTexture* texture_ = nullptr;
  bool cached_ = false;
};

std::vector<const ColoredVoxel*> drawn_voxels(const std::vector<std::span<const ColoredVoxel>>& parts) {
  std::vector<const ColoredVoxel*> out;
  for (const auto& part : parts) {
    for (const ColoredVoxel& v : part) {
      if (v.cls == VoxelClass::kNonground) out.push_back(&v);
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const auto* a, const auto* b) { return a->z_m < b->z_m; });
  return out;
}

cv::Mat blank_image(Box box, const TopViewOptions& opt, PixelFrame& frame) {
  if (!(opt.pixels_per_m > 0) || !std::isfinite(opt.pixels_per_m)) throw ConfigError("top view: pixels_per_m <= 0");
  const int room_px = opt.max_side_px - 2 * kTopViewMarginPx;
  if (room_px <= 0) throw ConfigError("top view: max_side_px leaves no room inside the margins");
  if (box.empty()) box = {0, 0, 0, 0};
  const double extent_m = std::max(box.x_max - box.x_min, box.y_max - box.y_min);
  frame = {box.x_min, box.y_max, std::min(opt.pixels_per_m, extent_m > 0 ? room_px / extent_m : opt.pixels_per_m)};
  const auto side = [&](double metres) {
    return static_cast<int>(std::ceil(metres * frame.scale)) + 2 * kTopViewMarginPx;
  };
  const int cols = std::min(side(box.x_max - box.x_min), opt.max_side_px);
  const int rows = std::min(side(box.y_max - box.y_min), opt.max_side_px);
  const auto& bg = kTopViewBackgroundBgr;
  return cv::Mat(rows, cols, CV_8UC3, cv::Scalar(bg[0], bg[1], bg[2]));
}

double cross(cv::Point2d a, cv::Point2d b, cv::Point2d c) {
  return (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
}

// Fills the pixels whose centres lie in the triangle (either winding) with shade(centre, w0, w1,
// w2), the w the centre's barycentric weights.
template <typename Shade>
void fill_triangle(cv::Mat& img, const std::array<cv::Point2d, 3>& p, Shade&& shade) {
  const double area = cross(p[0], p[1], p[2]);
  if (std::abs(area) < 1e-12) return;
  constexpr double kEdge = -1e-9;  // pixel centres on a shared edge belong to both triangles: no cracks
  const int c0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].x, p[1].x, p[2].x}))));
  const int c1 = std::min(img.cols - 1, static_cast<int>(std::ceil(std::max({p[0].x, p[1].x, p[2].x}))));
  const int r0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].y, p[1].y, p[2].y}))));
  const int r1 = std::min(img.rows - 1, static_cast<int>(std::ceil(std::max({p[0].y, p[1].y, p[2].y}))));
  for (int r = r0; r <= r1; ++r) {
    for (int c = c0; c <= c1; ++c) {
      const cv::Point2d q(c + 0.5, r + 0.5);
      const double w0 = cross(p[1], p[2], q) / area, w1 = cross(p[2], p[0], q) / area, w2 = 1.0 - w0 - w1;
      if (w0 < kEdge || w1 < kEdge || w2 < kEdge) continue;
      img.at<cv::Vec3b>(r, c) = shade(q, w0, w1, w2);
    }
  }
}

// `texels` null: the vertex colors interpolated; set: the texel under each pixel centre.
void draw_ground(cv::Mat& img, const PixelFrame& frame, const NodeMesh& m, TexelLookup* texels) {
  for (std::size_t t = 0; t + 2 < m.indices.size(); t += 3) {
    std::array<cv::Point2d, 3> p;
    std::array<cv::Vec3d, 3> bgr;
    bool valid = true;
    for (std::size_t k = 0; k < 3; ++k) {
      const std::uint32_t v = m.indices[t + k];
      if (v >= m.positions_m.size() || v >= m.colors.size()) valid = false;
      if (!valid) break;
      p[k] = frame.to_px(m.positions_m[v].x(), m.positions_m[v].y());
      const auto& c = m.colors[v];
      const Rgb8 rgb = c[3] != 0 ? Rgb8{c[0], c[1], c[2]} : kUnmappedVertexRgb;
      bgr[k] = cv::Vec3d(rgb[2], rgb[1], rgb[0]);
    }
    if (!valid) continue;
    if (texels != nullptr) {
      fill_triangle(img, p, [&](cv::Point2d q, double, double, double) { return (*texels)(frame.to_world(q)); });
      continue;
    }
    fill_triangle(img, p, [&](cv::Point2d, double w0, double w1, double w2) {
      const cv::Vec3d color = w0 * bgr[0] + w1 * bgr[1] + w2 * bgr[2];
      return cv::Vec3b(cv::saturate_cast<uchar>(color[0]), cv::saturate_cast<uchar>(color[1]),
                       cv::saturate_cast<uchar>(color[2]));
    });
  }
}

void draw_voxels(cv::Mat& img, const PixelFrame& frame, const std::vector<const ColoredVoxel*>& voxels) {
  if (voxels.empty()) return;
  cv::Mat ramp(1, 256, CV_8UC1), lut;
  for (int i = 0; i < 256; ++i) ramp.at<uchar>(0, i) = static_cast<uchar>(i);
  cv::applyColorMap(ramp, lut, cv::COLORMAP_TURBO);
  const double z_lo = voxels.front()->z_m;
  const double z_span = std::max(1e-6, static_cast<double>(voxels.back()->z_m) - z_lo);
  const double side_px = std::max(1.0, std::round(kTopViewVoxelSide_m * frame.scale));
  for (const ColoredVoxel* v : voxels) {
    cv::Scalar color;
    if (v->color_quality != 0) {
      color = cv::Scalar(v->b, v->g, v->r);
    } else {
      const auto level = static_cast<int>(std::lround(255.0 * (static_cast<double>(v->z_m) - z_lo) / z_span));
      const cv::Vec3b c = lut.at<cv::Vec3b>(0, level);
      color = cv::Scalar(c[0], c[1], c[2]);
    }
    // The pixels whose centres lie in the square [centre − side/2, centre + side/2).
    const cv::Point2d centre = frame.to_px(v->x_m, v->y_m);
    const int c0 = static_cast<int>(std::ceil(centre.x - side_px / 2 - 0.5));
    const int r0 = static_cast<int>(std::ceil(centre.y - side_px / 2 - 0.5));
    const int n = static_cast<int>(side_px);
    cv::rectangle(img, cv::Rect(c0, r0, n, n), color, cv::FILLED);
  }
}

// The longest 1, 2 or 5 × 10^k metres that is at most `max_m` (0.1 m at the least).
double nice_length_m(double max_m) {
  double best = 0.1;
  for (double decade = 0.1; decade <= 1e6; decade *= 10) {
    for (const double f : {1.0, 2.0, 5.0}) {
      if (f * decade <= max_m) best = f * decade;
    }
  }
  return best;
}

void draw_scale_bar(cv::Mat& img, double scale) {
  const double length_m = nice_length_m((img.cols - 2 * kTopViewMarginPx) / scale / 3.0);
  const int x0 = kTopViewMarginPx, x1 = x0 + static_cast<int>(std::lround(length_m * scale));
  const int y = img.rows - kTopViewMarginPx / 2;
  const cv::Scalar white(255, 255, 255);
  cv::line(img, {x0, y}, {x1, y}, white, 2);
  cv::line(img, {x0, y - 4}, {x0, y + 4}, white, 1);
  cv::line(img, {x1, y - 4}, {x1, y + 4}, white, 1);
  char label[32];
  std::snprintf(label, sizeof label, length_m >= 1 ? "%.0f m" : "%.1f m", length_m);
  cv::putText(img, label, {x1 + 6, y + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, white, 1, cv::LINE_AA);
}

}  // namespace

cv::Mat render_top_view(std::span<const NodeMesh> ground, const std::vector<std::span<const ColoredVoxel>>& voxels,
                        const TopViewOptions& options) {
  const std::vector<const ColoredVoxel*> drawn =
      options.draw_voxels ? drawn_voxels(voxels) : std::vector<const ColoredVoxel*>{};
  Box box;
  for (const NodeMesh& m : ground) {
    for (const Eigen::Vector3f& p : m.positions_m) box.add(p.x(), p.y());
  }
  for (const ColoredVoxel* v : drawn) box.add(v->x_m, v->y_m);

  PixelFrame frame;
  cv::Mat img = blank_image(box, options, frame);
  std::optional<TexelLookup> texels;
  if (options.textures != nullptr) {
    if (!(options.cell_size_m > 0)) throw ConfigError("top view: cell_size_m <= 0");
    texels.emplace(*options.textures, options.cell_size_m);
  }
  for (const NodeMesh& m : ground) draw_ground(img, frame, m, texels ? &*texels : nullptr);
  draw_voxels(img, frame, drawn);
  draw_scale_bar(img, frame.scale);
  return img;
}

void write_top_view_png(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<uchar> png;
  try {
    if (image.empty() || !cv::imencode(".png", image, png)) throw IoError(path.string() + ": cannot encode the image");
  } catch (const cv::Exception& e) {
    throw IoError(path.string() + ": cannot encode the image: " + e.what());
  }
  // Our own stream rather than cv::imwrite, so that a full disk is an error too.
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw IoError(path.string() + ": cannot create file");
  out.write(reinterpret_cast<const char*>(png.data()), static_cast<std::streamsize>(png.size()));
  out.close();
  if (!out) throw IoError(path.string() + ": write failed (disk full?)");
}

}  // namespace terrascope
