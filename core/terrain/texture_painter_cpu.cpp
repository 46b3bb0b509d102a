#include "core/terrain/texture_painter_cpu.hpp"

#include <atomic>
#include <cmath>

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

CpuTexturePainter::CpuTexturePainter(int threads) : pool_(threads) {}

std::size_t CpuTexturePainter::paint(const TextureJob& job, std::span<std::uint32_t> texels) {
  if (!valid_texture_job(job, texels)) return 0;
  const std::vector<cv::Mat>& images = job.images->bgr;
  // Only the texels whose quads have a vertex some view sees: the bounding box of those
  // vertices, one vertex (4 texels + 2) wider on each side.
  int vx0 = kJobGridSide, vx1 = -1, vy0 = kJobGridSide, vy1 = -1;
  for (int gy = 0; gy < kJobGridSide; ++gy) {
    for (int gx = 0; gx < kJobGridSide; ++gx) {
      if (job.visibility[static_cast<std::size_t>(gy * kJobGridSide + gx)] == 0U) continue;
      vx0 = std::min(vx0, gx), vx1 = std::max(vx1, gx), vy0 = std::min(vy0, gy), vy1 = std::max(vy1, gy);
    }
  }
  if (vx1 < 0) return 0;
  // Grid vertex g is node vertex g − 1 at texel (g − 1 + ½)·4 − ½; its quads reach 4 texels on.
  const int tx0 = std::max(0, (vx0 - 2) * 4), tx1 = std::min(kTextureSide, (vx1 + 1) * 4);
  const int ty0 = std::max(0, (vy0 - 2) * 4), ty1 = std::min(kTextureSide, (vy1 + 1) * 4);
  std::atomic<std::size_t> changed{0};
  const float range2 = job.range_m * job.range_m;
  auto rows = [&](std::size_t begin, std::size_t end) {
    std::size_t local = 0;
    TexelSurface surface;
    for (auto ty = static_cast<int>(begin) + ty0; ty < static_cast<int>(end) + ty0; ++ty) {
      for (int tx = tx0; tx < tx1; ++tx) {
        // Cheap rejection first: no view sees the quad's vertices.
        const float fx = (static_cast<float>(tx) + 0.5F) / 4.0F - 0.5F;
        const float fy = (static_cast<float>(ty) + 0.5F) / 4.0F - 0.5F;
        const int ix = static_cast<int>(std::floor(fx)), iy = static_cast<int>(std::floor(fy));
        const std::uint32_t* vis = job.visibility.data();
        if ((vis[grid_index(ix, iy)] | vis[grid_index(ix + 1, iy)] | vis[grid_index(ix, iy + 1)] |
             vis[grid_index(ix + 1, iy + 1)]) == 0U) {
          continue;
        }
        if (!texel_surface(job, tx, ty, surface)) continue;
        const std::uint32_t mask =
            vis[surface.vertices[0]] & vis[surface.vertices[1]] & vis[surface.vertices[2]];
        if (mask == 0U) continue;
        std::uint32_t& texel = texels[static_cast<std::size_t>(ty) * kTextureSide + static_cast<std::size_t>(tx)];
        const std::uint32_t old_texel = texel;
        const std::uint32_t old_quality = texel_quality(old_texel);
        int best_quality = 0;
        int best = -1;
        float best_u = 0.0F, best_v = 0.0F;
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
          if (quality > best_quality) best_quality = quality, best = static_cast<int>(k), best_u = u, best_v = v;
        }
        if (best < 0) continue;
        // Blend with what the texel holds unless the observation is much worse (below ¾ of it).
        const auto quality = static_cast<std::uint32_t>(best_quality);
        if (old_quality > 0 && 4 * quality < 3 * old_quality) continue;
        const cv::Mat& img = images[static_cast<std::size_t>(job.views[static_cast<std::size_t>(best)].image)];
        const int x0 = std::min(static_cast<int>(best_u), img.cols - 2);
        const int y0 = std::min(static_cast<int>(best_v), img.rows - 2);
        const float wx = best_u - static_cast<float>(x0), wy = best_v - static_cast<float>(y0);
        const auto* r0 = img.ptr<std::uint8_t>(y0) + x0 * 3;
        const auto* r1 = img.ptr<std::uint8_t>(y0 + 1) + x0 * 3;
        std::array<std::uint8_t, 3> bgr{};
        for (int ch = 0; ch < 3; ++ch) {
          const float top = static_cast<float>(r0[ch]) * (1.0F - wx) + static_cast<float>(r0[3 + ch]) * wx;
          const float bottom = static_cast<float>(r1[ch]) * (1.0F - wx) + static_cast<float>(r1[3 + ch]) * wx;
          const float value = top * (1.0F - wy) + bottom * wy;
          bgr[static_cast<std::size_t>(ch)] = static_cast<std::uint8_t>(std::clamp(std::floor(value + 0.5F), 0.0F, 255.0F));
        }
        if (old_quality > 0) {
          const std::uint32_t weight = old_quality + quality;
          for (std::size_t ch = 0; ch < 3; ++ch) {
            const std::uint32_t old_channel = (old_texel >> (8 * ch)) & 0xFFU;
            bgr[ch] = static_cast<std::uint8_t>((old_channel * old_quality + bgr[ch] * quality + weight / 2) / weight);
          }
        }
        texel = pack_texel(static_cast<std::uint8_t>(std::max(old_quality, quality)), bgr[2], bgr[1], bgr[0]);
        if (texel != old_texel) ++local;
      }
    }
    changed.fetch_add(local, std::memory_order_relaxed);
  };
  pool_.parallel_for(static_cast<std::size_t>(ty1 - ty0), 16, rows);
  return changed.load();
}

}  // namespace terrascope
