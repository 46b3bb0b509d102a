#include "core/terrain_pager.hpp"

#include <string>
#include <vector>

namespace terrascope {
namespace {

struct Rect {
  double x0, y0, x1, y1;  // half-open [x0, x1) × [y0, y1)
  bool overlaps(const Rect& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
  bool contains(const Rect& o) const { return x0 <= o.x0 && o.x1 <= x1 && y0 <= o.y0 && o.y1 <= y1; }
  Rect grown(double m) const { return {x0 - m, y0 - m, x1 + m, y1 + m}; }
};

Rect window_rect(const VoxelKey& center, const FlagMapConfig& c) {
  const double mu = c.voxel_size_m;
  return {(center.x - c.half_extent_x) * mu, (center.y - c.half_extent_y) * mu, (center.x + c.half_extent_x) * mu,
          (center.y + c.half_extent_y) * mu};
}

Rect node_rect(NodeKey k, double node_m) { return {k.x * node_m, k.y * node_m, (k.x + 1) * node_m, (k.y + 1) * node_m}; }

std::string node_name(const MapStore& store, NodeKey k) {
  return store.path().string() + ": node (" + std::to_string(k.x) + ", " + std::to_string(k.y) + ")";
}

}  // namespace

TerrainPager::TerrainPager(TerrainBuilder& terrain, std::unique_ptr<MapStore> reader,
                           const std::atomic<std::int64_t>& committed, PagingConfig config)
    : terrain_(terrain),
      reader_(std::move(reader)),
      committed_(committed),
      config_(config),
      node_m_(kNodeCells * terrain.config().mesh.cell_size_m) {
  for (const NodeKey& k : reader_->node_keys()) known_[k];
  for (const NodeKey& k : reader_->ground_node_keys()) known_[k].ground = true;
}

void TerrainPager::load(NodeKey key) {
  if (auto it = limbo_.find(key); it != limbo_.end()) {
    const Evicted& e = it->second;
    terrain_.restore(e.voxels, e.colors ? &*e.colors : nullptr, node_name(*reader_, key));
    limbo_.erase(it);
  } else {
    const std::vector<ColoredVoxel> voxels = reader_->voxels(key);
    const std::optional<Blob> colors = reader_->node_colors(key);
    terrain_.restore(voxels, colors ? &*colors : nullptr, node_name(*reader_, key));
  }
  resident_.insert(key);
  ++stats_.nodes_loaded;
  if (const GroundNode* node = terrain_.mdb().find(key)) known_[key].written_revision = node->revision;
}

void TerrainPager::on_window_moved(FlagMap& map, const std::optional<VoxelKey>& previous_center) {
  const Rect window = window_rect(map.center(), map.config());
  for (const auto& [key, known] : known_) {
    if (!resident_.contains(key) && node_rect(key, node_m_).overlaps(window)) load(key);
  }
  // The nodes whose voxels may have left the window before: all of them after a vertical move.
  const bool all = !previous_center || previous_center->z != map.center().z;
  const Rect before = previous_center ? window_rect(*previous_center, map.config()) : Rect{0, 0, 0, 0};
  auto restore = [&](std::span<const ColoredVoxel> voxels) {
    for (const ColoredVoxel& v : voxels) stats_.bits_restored += map.test_and_set(v.key) ? 1U : 0U;
  };
  for (const NodeKey& key : resident_) {
    const Rect r = node_rect(key, node_m_);
    if (!r.overlaps(window) || (!all && before.contains(r))) continue;
    if (const VoxelChunk* chunk = terrain_.pdb().find(key)) restore(chunk->voxels);
    if (const GroundNode* node = terrain_.mdb().find(key)) restore(node->voxels);
  }
}

void TerrainPager::write_colors(const GroundNode& node, Known& known, std::int64_t stamp_ns, StoreBatch& out) {
  out.node_colors.push_back({node.key, encode_node_colors(node), node.created_ns});
  known.written_revision = node.revision;
  known.written_ns = stamp_ns;
}

void TerrainPager::after_batch(const FlagMap& map, std::int64_t index, std::int64_t stamp_ns, StoreBatch& out) {
  out.voxels = terrain_.batch_voxels();
  for (const ColoredVoxel& v : out.voxels) {
    const NodeKey key = node_of(v.key);
    Known& known = known_[key];
    resident_.insert(key);
    if (v.cls == VoxelClass::kGround && !known.ground) {
      known.ground = true;
      out.new_nodes.push_back(key);
    }
  }
  const Rect keep = window_rect(map.center(), map.config()).grown(config_.evict_margin_m);
  std::vector<NodeKey> leaving;
  for (const NodeKey& key : resident_) {
    const bool evict = !node_rect(key, node_m_).overlaps(keep);
    if (evict) leaving.push_back(key);
    const GroundNode* node = terrain_.mdb().find(key);
    if (node == nullptr) continue;
    Known& known = known_[key];
    const bool due = known.written_ns == std::numeric_limits<std::int64_t>::min() ||
                     stamp_ns - known.written_ns >= config_.write_period_ns;
    if (node->revision > known.written_revision && (due || evict)) write_colors(*node, known, stamp_ns, out);
  }
  for (const NodeKey& key : leaving) {
    Evicted e{index, {}, std::nullopt};
    if (const GroundNode* node = terrain_.mdb().find(key)) e.colors = encode_node_colors(*node);
    e.voxels = terrain_.evict(key);
    limbo_.insert_or_assign(key, std::move(e));
    resident_.erase(key);
    ++stats_.nodes_evicted;
  }
  const std::int64_t committed = committed_.load();
  std::erase_if(limbo_, [&](const auto& entry) { return entry.second.batch <= committed; });
}

void TerrainPager::finish(StoreBatch& out) {
  for (const NodeKey& key : resident_) {
    const GroundNode* node = terrain_.mdb().find(key);
    if (node == nullptr) continue;
    Known& known = known_[key];
    if (node->revision > known.written_revision) write_colors(*node, known, out.stamp_ns, out);
  }
}

PagingStats TerrainPager::stats() const {
  PagingStats s = stats_;
  s.resident_nodes = resident_.size();
  return s;
}

TexturePager::TexturePager(TextureDatabase& tdb, std::unique_ptr<MapStore> reader,
                           const std::atomic<std::int64_t>& committed, PagingConfig config)
    : tdb_(tdb), reader_(std::move(reader)), committed_(committed), config_(config) {}

NodeTexture& TexturePager::texture(NodeKey key) {
  if (NodeTexture* t = tdb_.find(key)) return *t;
  if (auto it = limbo_.find(key); it != limbo_.end()) {
    NodeTexture& t = tdb_.insert(std::move(it->second.second));
    limbo_.erase(it);
    return t;
  }
  if (std::optional<StoredTexture> stored = reader_->texture(key)) {
    NodeTexture t(key);
    t.texels = std::move(stored->texels);
    t.revision = stored->revision;
    t.updated_ns = stored->stamp_ns;
    written_[key] = {stored->revision, std::numeric_limits<std::int64_t>::min()};
    ++loaded_;
    return tdb_.insert(std::move(t));
  }
  return tdb_.get_or_create(key);
}

void TexturePager::write(const NodeTexture& t, StoreBatch& out) {
  out.textures.push_back({t.key, t.updated_ns, t.revision, std::make_shared<const std::vector<std::uint32_t>>(t.texels)});
  written_[t.key] = {t.revision, out.stamp_ns};
}

void TexturePager::after_batch(const Eigen::Vector2d& robot_xy, std::int64_t index, std::int64_t stamp_ns,
                               StoreBatch& out) {
  const double node_m = config_.node_size_m;
  std::vector<NodeKey> leaving;
  for (const auto& [key, t] : tdb_.textures()) {
    const Eigen::Vector2d center((key.x + 0.5) * node_m, (key.y + 0.5) * node_m);
    const bool evict = (center - robot_xy).norm() > config_.texture_keep_m + node_m * 0.7072;
    if (evict) leaving.push_back(key);
    const Written& w = written_[key];
    const bool due = w.ns == std::numeric_limits<std::int64_t>::min() || stamp_ns - w.ns >= config_.write_period_ns;
    if (t.revision > w.revision && (due || evict)) write(t, out);
  }
  for (const NodeKey& key : leaving) {
    limbo_.insert_or_assign(key, std::pair{index, std::move(*tdb_.remove(key))});
    ++evicted_;
  }
  const std::int64_t committed = committed_.load();
  std::erase_if(limbo_, [&](const auto& entry) { return entry.second.first <= committed; });
}

void TexturePager::finish(StoreBatch& out) {
  for (const auto& [key, t] : tdb_.textures()) {
    if (t.revision > written_[key].revision) write(t, out);
  }
}

}  // namespace terrascope
