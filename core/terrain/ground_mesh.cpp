#include "core/terrain/ground_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace terrascope {
namespace {

constexpr float kHole = std::numeric_limits<float>::quiet_NaN();
constexpr auto kCells = static_cast<std::size_t>(kNodeCellCount);
constexpr std::size_t kInitialVoxels = 8192;  // a KITTI node gets ~5,000 ground voxels

// The gap-filling rule of filled_height() for a hole at (x, y), `at` giving a cell's measured
// height or NaN: along each axis, the nearest measured cell on either side; the gap between
// them is the number of holes, and only gaps of at most `reach` holes are bridged, linearly;
// the axes that bridge are averaged. NaN where none does.
template <typename Height>
float bridge_gap(const Height& at, int x, int y, int reach) {
  float sum = 0.0F;
  int axes = 0;
  for (const auto& [dx, dy] : {std::pair{1, 0}, std::pair{0, 1}}) {
    float before = kHole, after = kHole;
    int a = 1, b = 1;
    for (; a <= reach && std::isnan(before); ++a) before = at(x - a * dx, y - a * dy);
    for (; b <= reach && std::isnan(after); ++b) after = at(x + b * dx, y + b * dy);
    if (std::isnan(before) || std::isnan(after)) continue;
    const int da = a - 1, db = b - 1;  // distances to the two measured cells
    if (da + db - 1 > reach) continue;
    sum += before + (after - before) * static_cast<float>(da) / static_cast<float>(da + db);
    ++axes;
  }
  return axes == 0 ? kHole : sum / static_cast<float>(axes);
}

}  // namespace

int quad_triangles(float a, float b, float c, float d, float max_rise, std::array<std::array<int, 3>, 2>& out) {
  const std::array<float, 4> corner = {a, b, c, d};
  auto z = [&](int i) { return corner[static_cast<std::size_t>(i)]; };
  int count = 0;
  auto tri = [&](int i, int j, int k) {
    if (std::max({z(i), z(j), z(k)}) - std::min({z(i), z(j), z(k)}) > max_rise) return;
    out[static_cast<std::size_t>(count++)] = {i, j, k};
  };
  const bool ha = !std::isnan(a), hb = !std::isnan(b), hc = !std::isnan(c), hd = !std::isnan(d);
  const int present = ha + hb + hc + hd;
  if (present == 4) {
    if (std::abs(a - d) <= std::abs(b - c)) {
      tri(0, 1, 3);
      tri(0, 3, 2);
    } else {
      tri(0, 1, 2);
      tri(1, 3, 2);
    }
  } else if (present == 3) {
    if (!ha) tri(1, 3, 2);
    if (!hb) tri(0, 3, 2);
    if (!hc) tri(0, 1, 3);
    if (!hd) tri(0, 1, 2);
  }
  return count;
}

GroundNode::GroundNode(NodeKey k)
    : key(k),
      height_m(std::make_unique_for_overwrite<float[]>(kCells)),
      rgb(std::make_unique_for_overwrite<std::array<std::uint8_t, 3>[]>(kCells)),
      color_quality(kCells, 0),
      measured_bits(kCells / 64, 0),
      block_sums(static_cast<std::size_t>(kBlocksPerSide * kBlocksPerSide)) {
  voxels.reserve(kInitialVoxels);  // address space only: pages are touched as voxels arrive
}

float GroundNode::height_or_nan(int cell) const {
  return measured(cell) ? height_m[static_cast<std::size_t>(cell)] : kHole;
}

GroundMesh::GroundMesh(GroundMeshConfig config) : config_(config) {}

GroundNode& GroundMesh::add(const ColoredVoxel& v) {
  const CellKey c{v.key.x, v.key.y};
  const NodeKey k = node_of(c);
  if (last_ == nullptr || last_->key != k) {  // consecutive voxels mostly share a node
    auto [it, created] = nodes_.try_emplace(k, k);
    if (created) it->second.created_ns = v.stamp_ns;
    last_ = &it->second;
  }
  GroundNode& node = *last_;
  const int cell = cell_index_in_node(c);
  const auto i = static_cast<std::size_t>(cell);
  const int lx = cell % kNodeCells, ly = cell / kNodeCells;
  PlaneSums& sums = node.block_sums[static_cast<std::size_t>((ly / kBlockCells) * kBlocksPerSide + lx / kBlockCells)];
  const double mu = config_.cell_size_m;
  const double dx = (lx % kBlockCells + 0.5 - kBlockCells / 2.0) * mu;
  const double dy = (ly % kBlockCells + 0.5 - kBlockCells / 2.0) * mu;
  const auto z = static_cast<double>(v.z_m);
  if (!node.measured(cell)) {
    ++node.measured_cells;
    node.measured_bits[i >> 6] |= std::uint64_t{1} << (i & 63);
    node.height_m[i] = v.z_m;
    sums.n += 1, sums.sx += dx, sums.sy += dy, sums.sz += z;
    sums.sxx += dx * dx, sums.sxy += dx * dy, sums.syy += dy * dy, sums.sxz += dx * z, sums.syz += dy * z;
    ++node.shape_revision;
  } else if (v.z_m > node.height_m[i]) {
    ++node.shape_revision;
    const double rise = z - static_cast<double>(node.height_m[i]);
    node.height_m[i] = v.z_m;  // the vertex follows the top ground voxel of its cell
    sums.sz += rise, sums.sxz += dx * rise, sums.syz += dy * rise;
  }
  if (v.color_quality > node.color_quality[i]) {
    node.rgb[i] = {v.r, v.g, v.b};
    node.color_quality[i] = v.color_quality;
  }
  node.voxels.push_back(v);
  mark_changed(node);
  return node;
}

void GroundMesh::offer_color(CellKey c, std::array<std::uint8_t, 3> rgb, std::uint8_t quality) {
  GroundNode* node = find(node_of(c));
  if (node == nullptr) return;
  const auto i = static_cast<std::size_t>(cell_index_in_node(c));
  if (quality <= node->color_quality[i]) return;
  node->rgb[i] = rgb;
  node->color_quality[i] = quality;
  mark_changed(*node);
}

void GroundMesh::mark_changed(GroundNode& node) {
  ++node.revision;
  if (!node.dirty) {
    node.dirty = true;
    dirty_.push_back(node.key);
  }
}

std::optional<float> GroundMesh::height(CellKey c) const {
  const GroundNode* node = find(node_of(c));
  if (node == nullptr) return std::nullopt;
  const int cell = cell_index_in_node(c);
  if (!node->measured(cell)) return std::nullopt;
  return node->height_m[static_cast<std::size_t>(cell)];
}

std::optional<float> GroundMesh::filled_height(CellKey c) const {
  if (const auto h = height(c)) return h;
  const int reach = config_.max_gap_fill_cells;
  if (reach <= 0) return std::nullopt;
  const float z = bridge_gap([&](int x, int y) { return height({x, y}).value_or(kHole); }, c.x, c.y, reach);
  if (std::isnan(z)) return std::nullopt;
  return z;
}

std::optional<std::array<std::uint8_t, 4>> GroundMesh::color(CellKey c) const {
  const GroundNode* node = find(node_of(c));
  if (node == nullptr) return std::nullopt;
  const auto i = static_cast<std::size_t>(cell_index_in_node(c));
  if (node->color_quality[i] == 0) return std::nullopt;
  return std::array<std::uint8_t, 4>{node->rgb[i][0], node->rgb[i][1], node->rgb[i][2], 255};
}

const GroundNode* GroundMesh::find(NodeKey k) const {
  const auto it = nodes_.find(k);
  return it == nodes_.end() ? nullptr : &it->second;
}

GroundNode* GroundMesh::find(NodeKey k) {
  const auto it = nodes_.find(k);
  return it == nodes_.end() ? nullptr : &it->second;
}

std::vector<NodeKey> GroundMesh::take_dirty() {
  for (const NodeKey& k : dirty_) nodes_.at(k).dirty = false;
  return std::exchange(dirty_, {});
}

std::optional<GroundNode> GroundMesh::remove(NodeKey k) {
  const auto it = nodes_.find(k);
  if (it == nodes_.end()) return std::nullopt;
  if (last_ == &it->second) last_ = nullptr;
  if (it->second.dirty) std::erase(dirty_, k);
  std::optional<GroundNode> node(std::move(it->second));
  nodes_.erase(it);
  return node;
}

Eigen::Vector2f GroundMesh::cell_center_m(CellKey c) const {
  const double mu = config_.cell_size_m;
  return {static_cast<float>((c.x + 0.5) * mu), static_cast<float>((c.y + 0.5) * mu)};
}

CellKey GroundMesh::cell_of(float x_m, float y_m) const {
  const double mu = config_.cell_size_m;
  return {static_cast<std::int32_t>(std::floor(static_cast<double>(x_m) / mu)),
          static_cast<std::int32_t>(std::floor(static_cast<double>(y_m) / mu))};
}

std::optional<std::array<std::uint8_t, 4>> GroundMesh::vertex_color(CellKey c) const {
  if (const auto rgba = color(c)) return rgba;
  // A gap-filled or not-yet-colored vertex borrows the color of an adjacent vertex.
  for (const auto& [dx, dy] : {std::pair{-1, 0}, std::pair{1, 0}, std::pair{0, -1}, std::pair{0, 1}}) {
    if (const auto rgba = color({c.x + dx, c.y + dy})) return rgba;
  }
  return std::nullopt;
}

void GroundMesh::height_grid(NodeKey k, int border, std::span<float> out, float hole) const {
  const int side = kNodeCells + 2 * border;
  const int reach = std::max(0, config_.max_gap_fill_cells);
  // Measured heights of the region plus `reach` more cells each way, from at most 3 × 3 nodes.
  const int pad = border + reach;
  const int wide = kNodeCells + 2 * pad;
  std::vector<float> measured(static_cast<std::size_t>(wide * wide), kHole);
  const CellKey origin = first_cell(k);
  const int lo = -pad, hi = kNodeCells + pad;  // node-local cell range [lo, hi)
  for (int ny = floor_div(lo, kNodeCells); ny <= floor_div(hi - 1, kNodeCells); ++ny) {
    for (int nx = floor_div(lo, kNodeCells); nx <= floor_div(hi - 1, kNodeCells); ++nx) {
      const GroundNode* node = find({k.x + nx, k.y + ny});
      if (node == nullptr) continue;
      const int x0 = std::max(lo, nx * kNodeCells), x1 = std::min(hi, (nx + 1) * kNodeCells);
      const int y0 = std::max(lo, ny * kNodeCells), y1 = std::min(hi, (ny + 1) * kNodeCells);
      for (int ly = y0; ly < y1; ++ly) {
        for (int lx = x0; lx < x1; ++lx) {
          const int cell = cell_index_in_node({origin.x + lx, origin.y + ly});
          measured[static_cast<std::size_t>((ly + pad) * wide + lx + pad)] = node->height_or_nan(cell);
        }
      }
    }
  }
  auto at = [&](int lx, int ly) { return measured[static_cast<std::size_t>((ly + pad) * wide + lx + pad)]; };
  for (int ly = -border; ly < kNodeCells + border; ++ly) {
    for (int lx = -border; lx < kNodeCells + border; ++lx) {
      float value = at(lx, ly);
      if (std::isnan(value) && reach > 0) value = bridge_gap(at, lx, ly, reach);
      out[static_cast<std::size_t>((ly + border) * side + lx + border)] = std::isnan(value) ? hole : value;
    }
  }
}

NodeMesh GroundMesh::build_mesh(NodeKey k) const {
  NodeMesh mesh;
  mesh.key = k;
  if (find(k) == nullptr) return mesh;
  // The node's cells plus one row and column of its +x / +y neighbours: the strip between
  // nodes belongs to the node on the lower side and uses both nodes' border vertices.
  constexpr int kSide = kNodeCells + 1;
  const CellKey origin = first_cell(k);
  std::vector<float> h(static_cast<std::size_t>(kSide * kSide), kHole);
  for (int ly = 0; ly < kSide; ++ly) {
    for (int lx = 0; lx < kSide; ++lx) {
      if (const auto z = filled_height({origin.x + lx, origin.y + ly}))
        h[static_cast<std::size_t>(ly * kSide + lx)] = *z;
    }
  }
  std::vector<std::int32_t> vertex(h.size(), -1);
  auto id = [&](int lx, int ly) -> std::uint32_t {
    const auto i = static_cast<std::size_t>(ly * kSide + lx);
    if (vertex[i] < 0) {
      const CellKey c{origin.x + lx, origin.y + ly};
      vertex[i] = static_cast<std::int32_t>(mesh.positions_m.size());
      const Eigen::Vector2f xy = cell_center_m(c);
      mesh.positions_m.emplace_back(xy.x(), xy.y(), h[i]);
      mesh.colors.push_back(vertex_color(c).value_or(std::array<std::uint8_t, 4>{0, 0, 0, 0}));
      mesh.cell_x.push_back(c.x);
      mesh.cell_y.push_back(c.y);
    }
    return static_cast<std::uint32_t>(vertex[i]);
  };
  auto at = [&](int lx, int ly) { return h[static_cast<std::size_t>(ly * kSide + lx)]; };
  // A triangle rising more than max_triangle_rise_m is not ground surface but a step to a
  // stray vertex (a misclassified voxel on a wall or in a canopy): left open, not drawn as a
  // curtain.
  const auto max_rise = static_cast<float>(config_.max_triangle_rise_m);
  std::array<std::array<int, 3>, 2> tris{};
  for (int ly = 0; ly < kNodeCells; ++ly) {
    for (int lx = 0; lx < kNodeCells; ++lx) {
      const int n = quad_triangles(at(lx, ly), at(lx + 1, ly), at(lx, ly + 1), at(lx + 1, ly + 1), max_rise, tris);
      for (int t = 0; t < n; ++t) {
        for (const int corner : tris[static_cast<std::size_t>(t)]) mesh.indices.push_back(id(lx + (corner & 1), ly + (corner >> 1)));
      }
    }
  }
  return mesh;
}

std::size_t GroundMesh::memory_bytes() const {
  constexpr std::size_t kPerCell = sizeof(float) + 3 + 1;
  std::size_t bytes = 0;
  for (const auto& [key, node] : nodes_) {
    bytes += sizeof(GroundNode) + kCells * kPerCell + kCells / 8 + node.voxels.capacity() * sizeof(ColoredVoxel);
  }
  return bytes;
}

}  // namespace terrascope
