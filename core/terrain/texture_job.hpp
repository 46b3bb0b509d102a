#pragma once
// One unit of texture-mapping work (paper Eq. 3 per destination texel, docs/architecture.md §3–5):
// a node's mesh heights, the camera images of a batch and, per mesh vertex, which of those
// cameras see it. The CPU reference (core/terrain/texture_painter_cpu) and the GLSL compute shader
// (gpu/, resources/shaders/paint_node_texture.comp) implement exactly this mapping:
//
// For texel (tx, ty), with s = cell/4 and vertex i of the node at node-local (i + ½)·cell:
//   fx = (tx + ½)/4 − ½, ix = ⌊fx⌋, ax = fx − ix   (likewise y; ix ∈ [−1, 127], all exact)
//   the quad's heights a = H(ix, iy), b = H(ix+1, iy), c = H(ix, iy+1), d = H(ix+1, iy+1)
//   (H(i, j) = heights[(j + 1)·kJobGridSide + i + 1], kNoHeight for a hole) is split as the
//   MDB splits it (GroundMesh::build_mesh): with all four present along the diagonal of the
//   smaller height difference, |a − d| ≤ |b − c| → (a, b, d) for ax ≥ ay, else (a, d, c);
//   otherwise (b, d, c) for ax + ay > 1, else (a, b, c). With three present, the one triangle
//   they make, if the texel lies in it (!a: ax + ay ≥ 1; !b: ay ≥ ax; !c: ax ≥ ay;
//   !d: ax + ay ≤ 1). No triangle, or one rising more than max_rise_m: the texel is not on
//   the mesh and is left as it is.
//   The texel's point is p = ((tx + ½)·s, (ty + ½)·s, z) in node-local metres, z and the
//   upward normal n from the triangle's plane:
//     (a, b, d): z = a + (b − a)·ax + (d − b)·ay        gradient (b − a, d − b)/cell
//     (a, d, c): z = a + (d − c)·ax + (c − a)·ay        gradient (d − c, c − a)/cell
//     (a, b, c): z = a + (b − a)·ax + (c − a)·ay        gradient (b − a, c − a)/cell
//     (b, d, c): z = d + (c − d)·(1 − ax) + (b − d)·(1 − ay)   gradient (d − c, d − b)/cell
//     n = normalize(−gx, −gy, 1)
//   Candidate views: the bits set in the AND of the triangle's three vertex masks (a texel is
//   painted only by a camera that sees its whole triangle: at an occlusion's edge the texels
//   stay unmapped rather than take the occluder's color; letting two of three vertices do
//   scored 0.5 dB worse on the 60 s drive for 0.6 % more observed texels on KITTI). For view
//   v: q = P_v·(p, 1); skip unless q.z > 1e-3, u = q.x/q.z ∈ [0, w − 1], v = q.y/q.z ∈
//   [0, h − 1] and the distance d = |p − c_v| ≤ range_m; r = |(u, v) − principal| /
//   corner_radius; cosine = n·(c_v − p)/d; quality = texel_view_quality(d, r, cosine). The
//   view of highest quality q wins (the lower index on a tie). Its color: bilinear at (u, v)
//   with pixel centres at integer coordinates, x0 = min(⌊u⌋, w − 2), x1 = x0 + 1 (same in y),
//   each channel ⌊value + ½⌋. The texel (quality q0, color c0) then takes it if q0 = 0; blends
//   it if 4q ≥ 3q0: c = ⌊(c0·q0 + c·q + ⌊(q0 + q)/2⌋) / (q0 + q)⌋ per channel (integers), X =
//   max(q0, q) — observations of about the best quality average their noise out, much worse
//   ones leave the texel alone. A texel counts as changed when its value changed.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <opencv2/core/mat.hpp>

#include "core/geometry/grid.hpp"
#include "core/geometry/node_key.hpp"
#include "core/terrain/node_texture.hpp"

namespace terrascope {

inline constexpr int kJobGridSide = kNodeCells + 2;  // the node's vertices plus a one-vertex border
inline constexpr int kJobGridVertices = kJobGridSide * kJobGridSide;
inline constexpr float kNoHeight = -1.0e30F;  // a hole in TextureJob::heights
inline constexpr int kMaxJobViews = 32;       // one visibility bit per view

// The quality of a texel's observation: closer, more central in the image and more frontal
// (the surface facing the camera) is better. 1–255.
inline std::uint8_t texel_view_quality(float distance_m, float radius_fraction, float cosine) {
  const float proximity = 1.0F / (1.0F + std::max(distance_m, 0.0F) / 10.0F);
  const float r = std::clamp(radius_fraction, 0.0F, 1.0F);
  const float centrality = 1.0F - 0.5F * r * r;
  const float frontal = 0.25F + 0.75F * std::clamp(cosine, 0.0F, 1.0F);
  const float q = std::floor(255.0F * proximity * centrality * frontal + 0.5F);
  return static_cast<std::uint8_t>(std::clamp(q, 1.0F, 255.0F));
}

// The camera images of one batch, shared by all of its jobs (the GL path uploads them once).
struct TextureImages {
  std::uint64_t id = 0;           // unique per set: a painter may cache uploads by it (0: never cached)
  std::vector<cv::Mat> bgr;       // 8-bit BGR, continuous
  std::vector<int> camera_index;  // the rig's camera of each image
  std::int64_t stamp_ns = 0;      // the newest image's time
};

// One image as seen from one node: the projection in node-local coordinates.
struct TextureView {
  int image = 0;                   // index into TextureImages::bgr
  std::array<float, 12> P{};       // 3 × 4 row-major: node-local metres → homogeneous pixels
  std::array<float, 3> center_m{}; // the camera centre, node-local
  std::array<float, 2> principal_px{};
  float corner_radius_px = 1.0F;   // principal point to the farthest image corner
};

struct TextureJob {
  NodeKey key;
  std::array<double, 3> origin_m{};  // world ENU of the node-local origin (south-west corner, z = 0)
  float cell_size_m = static_cast<float>(GridConfig{}.cell_size_m());
  float range_m = 30.0F;
  float max_rise_m = 0.5F;
  std::vector<float> heights;             // kJobGridVertices, node-local z (= world z)
  std::vector<std::uint32_t> visibility;  // kJobGridVertices, bit v: views[v] sees the vertex
  std::vector<TextureView> views;         // ≤ kMaxJobViews
  std::shared_ptr<const TextureImages> images;
};

// An image a view can sample: 8-bit BGR, at least 2 × 2 (bilinear needs a neighbour).
bool paintable_image(const cv::Mat& bgr);
// Whether a painter can paint the job into `texels`: grids and texture of the right sizes, at
// most kMaxJobViews views, each on a paintable image with a positive, finite corner radius.
// Painters paint nothing for a job that is not.
bool valid_texture_job(const TextureJob& job, std::span<const std::uint32_t> texels);

// Paints a job into a node texture; returns the number of texels it changed. A painter is
// used from one thread (the GL one owns a context current there).
class TexturePainter {
 public:
  virtual ~TexturePainter() = default;
  virtual std::size_t paint(const TextureJob& job, std::span<std::uint32_t> texels) = 0;
  virtual const char* name() const = 0;
};

}  // namespace terrascope
