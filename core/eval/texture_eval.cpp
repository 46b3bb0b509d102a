#include "core/eval/texture_eval.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/terrain/texture_painter_cpu.hpp"

namespace terrascope {
namespace {

constexpr int kBorder = 1;
static_assert(kNodeCells + 2 * kBorder == kJobGridSide);

// A texture job of node k carrying only the mesh (for texel_surface()).
TextureJob mesh_job(const GroundMesh& mdb, NodeKey k) {
  TextureJob job;
  job.key = k;
  job.cell_size_m = static_cast<float>(mdb.config().cell_size_m);
  job.max_rise_m = static_cast<float>(mdb.config().max_triangle_rise_m);
  job.heights.resize(kJobGridVertices);
  mdb.height_grid(k, kBorder, job.heights, kNoHeight);
  return job;
}

// The vertex colors of the node's grid (with its border), A = 0 where none.
std::vector<std::array<std::uint8_t, 4>> vertex_colors(const GroundMesh& mdb, NodeKey k) {
  std::vector<std::array<std::uint8_t, 4>> colors(kJobGridVertices, {0, 0, 0, 0});
  const CellKey origin = first_cell(k);
  for (int gy = 0; gy < kJobGridSide; ++gy) {
    for (int gx = 0; gx < kJobGridSide; ++gx) {
      if (const auto c = mdb.vertex_color({origin.x + gx - kBorder, origin.y + gy - kBorder}))
        colors[static_cast<std::size_t>(gy * kJobGridSide + gx)] = *c;
    }
  }
  return colors;
}

// The color at the texel, interpolated from its triangle's vertices with the weights that
// reproduce the triangle's plane at the texel (barycentric in the x, y plane).
std::optional<std::array<float, 3>> interpolate(const TexelSurface& s, const TextureJob& job,
                                                const std::vector<std::array<std::uint8_t, 4>>& colors) {
  std::array<Eigen::Vector2f, 3> xy;
  for (std::size_t i = 0; i < 3; ++i) {
    const int v = s.vertices[i];
    if (colors[static_cast<std::size_t>(v)][3] == 0) return std::nullopt;
    const int gx = v % kJobGridSide - kBorder, gy = v / kJobGridSide - kBorder;
    xy[i] = {(static_cast<float>(gx) + 0.5F) * job.cell_size_m, (static_cast<float>(gy) + 0.5F) * job.cell_size_m};
  }
  const Eigen::Vector2f p(s.p[0], s.p[1]);
  const Eigen::Vector2f e1 = xy[1] - xy[0], e2 = xy[2] - xy[0], d = p - xy[0];
  const float det = e1.x() * e2.y() - e1.y() * e2.x();
  if (std::abs(det) < 1e-12F) return std::nullopt;
  const float w1 = (d.x() * e2.y() - d.y() * e2.x()) / det;
  const float w2 = (e1.x() * d.y() - e1.y() * d.x()) / det;
  const float w0 = 1.0F - w1 - w2;
  std::array<float, 3> rgb{};
  for (std::size_t c = 0; c < 3; ++c) {
    rgb[c] = w0 * colors[static_cast<std::size_t>(s.vertices[0])][c] +
             w1 * colors[static_cast<std::size_t>(s.vertices[1])][c] +
             w2 * colors[static_cast<std::size_t>(s.vertices[2])][c];
  }
  return rgb;
}

double psnr(double mse) { return mse > 0.0 ? 10.0 * std::log10(255.0 * 255.0 / mse) : std::numeric_limits<double>::infinity(); }

}  // namespace

double TextureScores::texture_psnr_db() const { return psnr(texture_mse); }
double TextureScores::color_mesh_psnr_db() const { return psnr(color_mesh_mse); }

TextureScores evaluate_textures(const TextureDatabase& tdb, const GroundMesh& mdb, const GroundTruthColor& truth,
                                int stride, const GroundTruthCategory& category, std::vector<TextureScores>* by_category) {
  TextureScores scores;
  double texture_se = 0.0, mesh_se = 0.0;
  std::vector<std::array<double, 2>> category_se;  // texture, color mesh
  if (by_category != nullptr) by_category->clear();
  stride = std::max(stride, 1);
  const double node_m = kNodeCells * mdb.config().cell_size_m;
  for (const auto& [key, texture] : tdb.textures()) {
    if (mdb.find(key) == nullptr) continue;
    const TextureJob job = mesh_job(mdb, key);
    const auto colors = vertex_colors(mdb, key);
    TexelSurface s;
    for (int ty = 0; ty < kTextureSide; ty += stride) {
      for (int tx = 0; tx < kTextureSide; tx += stride) {
        const std::uint32_t t = texture.texels[static_cast<std::size_t>(ty * kTextureSide + tx)];
        if (texel_quality(t) == 0 || !texel_surface(job, tx, ty, s)) continue;
        const auto mesh_rgb = interpolate(s, job, colors);
        if (!mesh_rgb) continue;
        const double x = key.x * node_m + static_cast<double>(s.p[0]);
        const double y = key.y * node_m + static_cast<double>(s.p[1]);
        const std::array<std::uint8_t, 3> want = truth(x, y);
        const std::array<std::uint8_t, 3> got = {texel_r(t), texel_g(t), texel_b(t)};
        double st = 0.0, sm = 0.0;
        for (std::size_t c = 0; c < 3; ++c) {
          const double dt = static_cast<double>(got[c]) - want[c];
          const double dm = std::round(static_cast<double>((*mesh_rgb)[c])) - want[c];
          st += dt * dt;
          sm += dm * dm;
        }
        texture_se += st;
        mesh_se += sm;
        ++scores.texels;
        if (by_category != nullptr && category) {
          const auto k = static_cast<std::size_t>(std::max(0, category(x, y)));
          if (k >= by_category->size()) by_category->resize(k + 1), category_se.resize(k + 1, {0.0, 0.0});
          category_se[k][0] += st, category_se[k][1] += sm;
          ++(*by_category)[k].texels;
        }
      }
    }
  }
  if (scores.texels > 0) {
    scores.texture_mse = texture_se / (3.0 * static_cast<double>(scores.texels));
    scores.color_mesh_mse = mesh_se / (3.0 * static_cast<double>(scores.texels));
  }
  if (by_category != nullptr) {
    for (std::size_t k = 0; k < by_category->size(); ++k) {
      TextureScores& c = (*by_category)[k];
      if (c.texels == 0) continue;
      c.texture_mse = category_se[k][0] / (3.0 * static_cast<double>(c.texels));
      c.color_mesh_mse = category_se[k][1] / (3.0 * static_cast<double>(c.texels));
    }
  }
  return scores;
}

NodeTexture color_mesh_texture(const GroundMesh& mdb, NodeKey k) {
  NodeTexture out(k);
  if (mdb.find(k) == nullptr) return out;
  const TextureJob job = mesh_job(mdb, k);
  const auto colors = vertex_colors(mdb, k);
  TexelSurface s;
  for (int ty = 0; ty < kTextureSide; ++ty) {
    for (int tx = 0; tx < kTextureSide; ++tx) {
      if (!texel_surface(job, tx, ty, s)) continue;
      const auto rgb = interpolate(s, job, colors);
      if (!rgb) continue;
      auto byte = [](float v) { return static_cast<std::uint8_t>(std::clamp(std::round(v), 0.0F, 255.0F)); };
      out.texels[static_cast<std::size_t>(ty * kTextureSide + tx)] =
          pack_texel(255, byte((*rgb)[0]), byte((*rgb)[1]), byte((*rgb)[2]));
    }
  }
  return out;
}

}  // namespace terrascope
