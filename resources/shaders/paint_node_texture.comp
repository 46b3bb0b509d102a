#version 430
// The GL twin of the CPU texture painter (core/terrain/texture_painter_cpu.cpp): core/terrain/texture_job.hpp
// states the mapping, one invocation per texel of the 512 × 512 node texture. Every float
// expression that decides a texel (its height and normal, the projection, the quality, the
// color) is `precise` and written in the CPU's order, so the compiler neither fuses it into
// FMAs nor reorders it: both paths then agree bit for bit almost everywhere.

layout(local_size_x = 16, local_size_y = 16) in;

const int kNodeCells = 128;
const int kGridSide = kNodeCells + 2;  // kJobGridSide: the node's vertices and a one-vertex border
const int kTextureSide = kNodeCells * 4;
const float kNoHeight = -1.0e30;  // holes are marked by value: NaN tests do not survive fast math

// One view, std430: gpu/gl_texture_painter.cpp fills the same layout.
struct View {
  vec4 P[3];           // rows of the 3 × 4 projection, node-local metres → homogeneous pixels
  vec4 center_radius;  // camera centre (node-local metres), corner radius (px)
  vec4 principal;      // principal point (px), unused, unused
  uvec4 image;         // byte offset into image_words, row stride (bytes), width, height
};

layout(std430, binding = 0) readonly buffer Heights { float heights[]; };
layout(std430, binding = 1) readonly buffer Visibility { uint visibility[]; };
layout(std430, binding = 2) readonly buffer Views { View views[]; };
layout(std430, binding = 3) readonly buffer Images { uint image_words[]; };  // 8-bit BGR, packed
layout(std430, binding = 4) buffer Texels { uint texels[]; };                // XRGB
layout(binding = 0, offset = 0) uniform atomic_uint changed;

layout(location = 0) uniform float cell_size_m;
layout(location = 1) uniform float range_m;
layout(location = 2) uniform float max_rise_m;
layout(location = 3) uniform int view_count;

int grid_index(int ix, int iy) { return (iy + 1) * kGridSide + ix + 1; }

uint image_byte(uint offset) { return (image_words[offset >> 2] >> ((offset & 3u) * 8u)) & 0xFFu; }

// core/terrain/texture_job.hpp: texel_view_quality.
uint texel_view_quality(float distance_m, float radius_fraction, float cosine) {
  precise float proximity = 1.0 / (1.0 + max(distance_m, 0.0) / 10.0);
  precise float r = clamp(radius_fraction, 0.0, 1.0);
  precise float centrality = 1.0 - 0.5 * r * r;
  precise float frontal = 0.25 + 0.75 * clamp(cosine, 0.0, 1.0);
  precise float q = floor(255.0 * proximity * centrality * frontal + 0.5);
  return uint(clamp(q, 1.0, 255.0));
}

// core/terrain/texture_painter_cpu.cpp: texel_surface.
bool texel_surface(ivec2 t, out vec3 p, out vec3 n, out ivec3 vertices) {
  const float fx = (float(t.x) + 0.5) / 4.0 - 0.5;  // exact: quarters
  const float fy = (float(t.y) + 0.5) / 4.0 - 0.5;
  const int ix = int(floor(fx));
  const int iy = int(floor(fy));
  const float ax = fx - float(ix);
  const float ay = fy - float(iy);
  const int ia = grid_index(ix, iy), ib = grid_index(ix + 1, iy);
  const int ic = grid_index(ix, iy + 1), id = grid_index(ix + 1, iy + 1);
  const float a = heights[ia], b = heights[ib], c = heights[ic], d = heights[id];
  const bool ha = a > kNoHeight, hb = b > kNoHeight, hc = c > kNoHeight, hd = d > kNoHeight;
  const int kNone = 0, kABD = 1, kADC = 2, kABC = 3, kBDC = 4;
  int tri = kNone;
  if (ha && hb && hc && hd) {
    if (abs(a - d) <= abs(b - c)) {
      tri = ax >= ay ? kABD : kADC;
    } else {
      tri = ax + ay > 1.0 ? kBDC : kABC;
    }
  } else if (int(ha) + int(hb) + int(hc) + int(hd) == 3) {
    if (!ha && ax + ay >= 1.0) tri = kBDC;
    if (!hb && ay >= ax) tri = kADC;
    if (!hc && ax >= ay) tri = kABD;
    if (!hd && ax + ay <= 1.0) tri = kABC;
  }
  if (tri == kNone) return false;
  precise float z, gx, gy;
  float lo, hi;
  if (tri == kABD) {
    z = a + (b - a) * ax + (d - b) * ay, gx = b - a, gy = d - b;
    lo = min(a, min(b, d)), hi = max(a, max(b, d));
    vertices = ivec3(ia, ib, id);
  } else if (tri == kADC) {
    z = a + (d - c) * ax + (c - a) * ay, gx = d - c, gy = c - a;
    lo = min(a, min(d, c)), hi = max(a, max(d, c));
    vertices = ivec3(ia, id, ic);
  } else if (tri == kABC) {
    z = a + (b - a) * ax + (c - a) * ay, gx = b - a, gy = c - a;
    lo = min(a, min(b, c)), hi = max(a, max(b, c));
    vertices = ivec3(ia, ib, ic);
  } else {
    z = d + (c - d) * (1.0 - ax) + (b - d) * (1.0 - ay), gx = d - c, gy = d - b;
    lo = min(b, min(d, c)), hi = max(b, max(d, c));
    vertices = ivec3(ib, id, ic);
  }
  if (hi - lo > max_rise_m) return false;
  precise float s = cell_size_m * 0.25;
  precise float px = (float(t.x) + 0.5) * s;
  precise float py = (float(t.y) + 0.5) * s;
  p = vec3(px, py, z);
  precise float ngx = gx / cell_size_m;
  precise float ngy = gy / cell_size_m;
  precise float inv = 1.0 / sqrt(ngx * ngx + ngy * ngy + 1.0);
  precise float nx = -ngx * inv;
  precise float ny = -ngy * inv;
  n = vec3(nx, ny, inv);
  return true;
}

void main() {
  const ivec2 t = ivec2(gl_GlobalInvocationID.xy);
  if (t.x >= kTextureSide || t.y >= kTextureSide) return;

  // Cheap rejection first: no view sees the quad's vertices.
  const float fx = (float(t.x) + 0.5) / 4.0 - 0.5;
  const float fy = (float(t.y) + 0.5) / 4.0 - 0.5;
  const int ix = int(floor(fx)), iy = int(floor(fy));
  if ((visibility[grid_index(ix, iy)] | visibility[grid_index(ix + 1, iy)] | visibility[grid_index(ix, iy + 1)] |
       visibility[grid_index(ix + 1, iy + 1)]) == 0u) {
    return;
  }
  vec3 p, n;
  ivec3 vertices;
  if (!texel_surface(t, p, n, vertices)) return;
  const uint mask = visibility[vertices.x] & visibility[vertices.y] & visibility[vertices.z];
  if (mask == 0u) return;

  const int texel_index = t.y * kTextureSide + t.x;
  const uint old_texel = texels[texel_index];
  const uint old_quality = old_texel >> 24;
  uint best_quality = 0u;
  int best = -1;
  float best_u = 0.0, best_v = 0.0;
  precise float range2 = range_m * range_m;
  for (int k = 0; k < view_count; ++k) {
    if (((mask >> uint(k)) & 1u) == 0u) continue;
    const vec4 P0 = views[k].P[0], P1 = views[k].P[1], P2 = views[k].P[2];
    precise float qx = P0.x * p.x + P0.y * p.y + P0.z * p.z + P0.w;
    precise float qy = P1.x * p.x + P1.y * p.y + P1.z * p.z + P1.w;
    precise float qz = P2.x * p.x + P2.y * p.y + P2.z * p.z + P2.w;
    if (!(qz > 1e-3)) continue;
    precise float u = qx / qz;
    precise float v = qy / qz;
    const uvec4 image = views[k].image;
    if (!(u >= 0.0 && v >= 0.0 && u <= float(image.z - 1u) && v <= float(image.w - 1u))) continue;
    const vec4 cr = views[k].center_radius;
    precise float dx = cr.x - p.x, dy = cr.y - p.y, dz = cr.z - p.z;
    precise float dist2 = dx * dx + dy * dy + dz * dz;
    if (dist2 > range2) continue;
    precise float dist = sqrt(dist2);
    precise float du = u - views[k].principal.x, dv = v - views[k].principal.y;
    precise float radius = sqrt(du * du + dv * dv) / cr.w;
    precise float cosine = (n.x * dx + n.y * dy + n.z * dz) / max(dist, 1e-6);
    const uint quality = texel_view_quality(dist, radius, cosine);
    if (quality > best_quality) {
      best_quality = quality;
      best = k;
      best_u = u;
      best_v = v;
    }
  }
  if (best < 0) return;
  // Blend with what the texel holds unless the observation is much worse (below ¾ of it).
  if (old_quality > 0u && 4u * best_quality < 3u * old_quality) return;

  // Bilinear, pixel centres at integer coordinates, each channel ⌊value + ½⌋.
  const uvec4 image = views[best].image;
  const int x0 = min(int(best_u), int(image.z) - 2);
  const int y0 = min(int(best_v), int(image.w) - 2);
  precise float wx = best_u - float(x0);
  precise float wy = best_v - float(y0);
  const uint r0 = image.x + uint(y0) * image.y + uint(x0) * 3u;
  const uint r1 = r0 + image.y;
  uint bgr[3];
  for (uint ch = 0u; ch < 3u; ++ch) {
    precise float top = float(image_byte(r0 + ch)) * (1.0 - wx) + float(image_byte(r0 + 3u + ch)) * wx;
    precise float bottom = float(image_byte(r1 + ch)) * (1.0 - wx) + float(image_byte(r1 + 3u + ch)) * wx;
    precise float value = top * (1.0 - wy) + bottom * wy;
    bgr[ch] = uint(clamp(floor(value + 0.5), 0.0, 255.0));
  }
  if (old_quality > 0u) {
    const uint weight = old_quality + best_quality;
    for (uint ch = 0u; ch < 3u; ++ch) {
      const uint old_channel = (old_texel >> (8u * ch)) & 0xffu;
      bgr[ch] = (old_channel * old_quality + bgr[ch] * best_quality + weight / 2u) / weight;
    }
  }
  const uint texel = (max(old_quality, best_quality) << 24) | (bgr[2] << 16) | (bgr[1] << 8) | bgr[0];
  if (texel == old_texel) return;
  texels[texel_index] = texel;
  atomicCounterIncrement(changed);
}
