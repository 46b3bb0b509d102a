#include "core/terrain/texture_painter_cpu.hpp"

#include <atomic>
#include <cmath>
#include <optional>

namespace terrascope {
namespace {

int grid_index(int ix, int iy) { return (iy + 1) * kJobGridSide + ix + 1; }

}  // namespace

bool texel_surface(const TextureJob& job, int tx, int ty, TexelSurface& out) {
  const float fx = (static_cast<float>(tx) + 0.5F) / 4.0F - 0.5F;
  const float fy = (static_cast<float>(ty) + 0.5F) / 4.0F - 0.5F;
  const int ix = static_cast<int>(std::floor(fx));
  const int iy = static_cast<int>(std::floor(fy));
  const float ax = fx - static_cast<float>(ix);
  const float ay = fy - static_cast<float>(iy);
  const int ia = grid_index(ix, iy), ib = grid_index(ix + 1, iy);
  const int ic = grid_index(ix, iy + 1), id = grid_index(ix + 1, iy + 1);
  const float* h = job.heights.data();
  const float a = h[ia], b = h[ib], c = h[ic], d = h[id];
  const bool ha = a > kNoHeight, hb = b > kNoHeight, hc = c > kNoHeight, hd = d > kNoHeight;
  enum { kNone, kABD, kADC, kABC, kBDC } tri = kNone;
  if (ha && hb && hc && hd) {
    if (std::abs(a - d) <= std::abs(b - c)) {
      tri = ax >= ay ? kABD : kADC;
    } else {
      tri = ax + ay > 1.0F ? kBDC : kABC;
    }
  } else if (static_cast<int>(ha) + hb + hc + hd == 3) {
    if (!ha && ax + ay >= 1.0F) tri = kBDC;
    if (!hb && ay >= ax) tri = kADC;
    if (!hc && ax >= ay) tri = kABD;
    if (!hd && ax + ay <= 1.0F) tri = kABC;
  }
  float z = 0.0F, gx = 0.0F, gy = 0.0F, lo = 0.0F, hi = 0.0F;
  switch (tri) {
    case kNone:
      return false;
    case kABD:
      z = a + (b - a) * ax + (d - b) * ay, gx = b - a, gy = d - b;
      lo = std::min({a, b, d}), hi = std::max({a, b, d});
      out.vertices = {ia, ib, id};
      break;
    case kADC:
      z = a + (d - c) * ax + (c - a) * ay, gx = d - c, gy = c - a;
      lo = std::min({a, d, c}), hi = std::max({a, d, c});
      out.vertices = {ia, id, ic};
      break;
    case kABC:
      z = a + (b - a) * ax + (c - a) * ay, gx = b - a, gy = c - a;
      lo = std::min({a, b, c}), hi = std::max({a, b, c});
      out.vertices = {ia, ib, ic};
      break;
    case kBDC:
      z = d + (c - d) * (1.0F - ax) + (b - d) * (1.0F - ay), gx = d - c, gy = d - b;
      lo = std::min({b, d, c}), hi = std::max({b, d, c});
      out.vertices = {ib, id, ic};
      break;
  }
  if (hi - lo > job.max_rise_m) return false;
  const float s = job.cell_size_m * 0.25F;
  out.p = {(static_cast<float>(tx) + 0.5F) * s, (static_cast<float>(ty) + 0.5F) * s, z};
  gx /= job.cell_size_m;
  gy /= job.cell_size_m;
  const float inv = 1.0F / std::sqrt(gx * gx + gy * gy + 1.0F);
  out.n = {-gx * inv, -gy * inv, inv};
  return true;
}

namespace {

// Texels [x0, x1) × [y0, y1).
struct TexelBox {
  int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
};

// Only the texels whose quads have a vertex some view sees: the bounding box of those
// vertices, one vertex (4 texels + 2) wider on each side. Nothing when no view sees a vertex.
std::optional<TexelBox> visible_texels(const TextureJob& job) {
  int vx0 = kJobGridSide, vx1 = -1, vy0 = kJobGridSide, vy1 = -1;
  for (int gy = 0; gy < kJobGridSide; ++gy) {
    for (int gx = 0; gx < kJobGridSide; ++gx) {
      if (job.visibility[static_cast<std::size_t>(gy * kJobGridSide + gx)] == 0U) continue;
      vx0 = std::min(vx0, gx), vx1 = std::max(vx1, gx), vy0 = std::min(vy0, gy), vy1 = std::max(vy1, gy);
    }
  }
  if (vx1 < 0) return std::nullopt;
  // Grid vertex g is node vertex g − 1 at texel (g − 1 + ½)·4 − ½; its quads reach 4 texels on.
  return TexelBox{std::max(0, (vx0 - 2) * 4), std::min(kTextureSide, (vx1 + 1) * 4), std::max(0, (vy0 - 2) * 4),
                  std::min(kTextureSide, (vy1 + 1) * 4)};
}

// The views that see some vertex of texel (tx, ty)'s quad (the OR of the four vertices' masks):
// the cheap rejection before the texel's surface.
inline std::uint32_t quad_views(const std::uint32_t* vis, int tx, int ty) {
  const float fx = (static_cast<float>(tx) + 0.5F) / 4.0F - 0.5F;
  const float fy = (static_cast<float>(ty) + 0.5F) / 4.0F - 0.5F;
  const int ix = static_cast<int>(std::floor(fx)), iy = static_cast<int>(std::floor(fy));
  return vis[grid_index(ix, iy)] | vis[grid_index(ix + 1, iy)] | vis[grid_index(ix, iy + 1)] |
         vis[grid_index(ix + 1, iy + 1)];
}

struct BestView {
  int quality = 0;
  int index = -1;  // into job.views; -1: none
  float u = 0.0F, v = 0.0F;
};

// The view of highest quality among those of `mask` that see the texel's point within range
// (the lower index on a tie).
inline BestView best_view(const TextureJob& job, const std::vector<cv::Mat>& images, const TexelSurface& surface,
                          std::uint32_t mask, float range2) {
  BestView best;
  const auto& p = surface.p;
  for (std::size_t k = 0; k < job.views.size(); ++k) {
    if (((mask >> k) & 1U) == 0U) continue;
    const TextureView& view = job.views[k];
    const auto& P = view.P;
    const float qx = P[0] * p[0] + P[1] * p[1] + P[2] * p[2] + P[3];
    const float qy = P[4] * p[0] + P[5] * p[1] + P[6] * p[2] + P[7];
    const float qz = P[8] * p[0] + P[9] * p[1] + P[10] * p[2] + P[11];
    if (!(qz > 1e-3F)) continue;
    const float u = qx / qz, v = qy / qz;
    const cv::Mat& img = images[static_cast<std::size_t>(view.image)];
    if (!(u >= 0.0F && v >= 0.0F && u <= static_cast<float>(img.cols - 1) && v <= static_cast<float>(img.rows - 1)))
      continue;
    const float dx = view.center_m[0] - p[0], dy = view.center_m[1] - p[1], dz = view.center_m[2] - p[2];
    const float dist2 = dx * dx + dy * dy + dz * dz;
    if (dist2 > range2) continue;
    const float dist = std::sqrt(dist2);
    const float du = u - view.principal_px[0], dv = v - view.principal_px[1];
    const float radius = std::sqrt(du * du + dv * dv) / view.corner_radius_px;
    const float cosine = (surface.n[0] * dx + surface.n[1] * dy + surface.n[2] * dz) / std::max(dist, 1e-6F);
    const int quality = texel_view_quality(dist, radius, cosine);
    if (quality > best.quality) best = {quality, static_cast<int>(k), u, v};
  }
  return best;
}

// The image's color at (u, v): bilinear with pixel centres at integer coordinates, each
// channel rounded.
inline std::array<std::uint8_t, 3> sample_bgr(const cv::Mat& img, float u, float v) {
  const int x0 = std::min(static_cast<int>(u), img.cols - 2);
  const int y0 = std::min(static_cast<int>(v), img.rows - 2);
  const float wx = u - static_cast<float>(x0), wy = v - static_cast<float>(y0);
  const auto* r0 = img.ptr<std::uint8_t>(y0) + x0 * 3;
  const auto* r1 = img.ptr<std::uint8_t>(y0 + 1) + x0 * 3;
  std::array<std::uint8_t, 3> bgr{};
  for (int ch = 0; ch < 3; ++ch) {
    const float top = static_cast<float>(r0[ch]) * (1.0F - wx) + static_cast<float>(r0[3 + ch]) * wx;
    const float bottom = static_cast<float>(r1[ch]) * (1.0F - wx) + static_cast<float>(r1[3 + ch]) * wx;
    const float value = top * (1.0F - wy) + bottom * wy;
    bgr[static_cast<std::size_t>(ch)] = static_cast<std::uint8_t>(std::clamp(std::floor(value + 0.5F), 0.0F, 255.0F));
  }
  return bgr;
}

// The texel after an observation of `quality` and color `bgr`: blended with what it holds
// (of `old_quality` > 0) by their qualities; its quality the larger.
inline std::uint32_t blend_texel(std::uint32_t old_texel, std::uint32_t old_quality, std::uint32_t quality,
                                 std::array<std::uint8_t, 3> bgr) {
  if (old_quality > 0) {
    const std::uint32_t weight = old_quality + quality;
    for (std::size_t ch = 0; ch < 3; ++ch) {
      const std::uint32_t old_channel = (old_texel >> (8 * ch)) & 0xFFU;
      bgr[ch] = static_cast<std::uint8_t>((old_channel * old_quality + bgr[ch] * quality + weight / 2) / weight);
    }
  }
  return pack_texel(static_cast<std::uint8_t>(std::max(old_quality, quality)), bgr[2], bgr[1], bgr[0]);
}

// Paints texel (tx, ty) (the mapping of core/terrain/texture_job.hpp); returns whether its
// value changed. `surface` is scratch space.
inline bool paint_texel(const TextureJob& job, const std::vector<cv::Mat>& images, int tx, int ty, float range2,
                        TexelSurface& surface, std::span<std::uint32_t> texels) {
  const std::uint32_t* vis = job.visibility.data();
  if (quad_views(vis, tx, ty) == 0U) return false;  // cheap rejection first: no view sees the quad's vertices
  if (!texel_surface(job, tx, ty, surface)) return false;
  const std::uint32_t mask = vis[surface.vertices[0]] & vis[surface.vertices[1]] & vis[surface.vertices[2]];
  if (mask == 0U) return false;
  std::uint32_t& texel = texels[static_cast<std::size_t>(ty) * kTextureSide + static_cast<std::size_t>(tx)];
  const std::uint32_t old_texel = texel;
  const std::uint32_t old_quality = texel_quality(old_texel);
  const BestView best = best_view(job, images, surface, mask, range2);
  if (best.index < 0) return false;
  // Blend with what the texel holds unless the observation is much worse (below ¾ of it).
  const auto quality = static_cast<std::uint32_t>(best.quality);
  if (old_quality > 0 && 4 * quality < 3 * old_quality) return false;
  const cv::Mat& img = images[static_cast<std::size_t>(job.views[static_cast<std::size_t>(best.index)].image)];
  texel = blend_texel(old_texel, old_quality, quality, sample_bgr(img, best.u, best.v));
  return texel != old_texel;
}

}  // namespace

CpuTexturePainter::CpuTexturePainter(int threads) : pool_(threads) {}

std::size_t CpuTexturePainter::paint(const TextureJob& job, std::span<std::uint32_t> texels) {
  if (!valid_texture_job(job, texels)) return 0;
  const std::vector<cv::Mat>& images = job.images->bgr;
  const std::optional<TexelBox> box = visible_texels(job);
  if (!box) return 0;
  std::atomic<std::size_t> changed{0};
  const float range2 = job.range_m * job.range_m;
  auto rows = [&](std::size_t begin, std::size_t end) {
    std::size_t local = 0;
    TexelSurface surface;
    for (auto ty = static_cast<int>(begin) + box->y0; ty < static_cast<int>(end) + box->y0; ++ty) {
      for (int tx = box->x0; tx < box->x1; ++tx) {
        if (paint_texel(job, images, tx, ty, range2, surface, texels)) ++local;
      }
    }
    changed.fetch_add(local, std::memory_order_relaxed);
  };
  pool_.parallel_for(static_cast<std::size_t>(box->y1 - box->y0), 16, rows);
  return changed.load();
}

}  // namespace terrascope
