#include "core/store/terrain_pager.hpp"

#include <chrono>
#include <functional>
#include <string>
#include <thread>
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

// Voxel key boxes, half-open in each axis.
struct KeyBox {
  std::int64_t lo[3], hi[3];
  bool empty() const { return lo[0] >= hi[0] || lo[1] >= hi[1] || lo[2] >= hi[2]; }
  KeyBox clipped(const KeyBox& o) const {
    KeyBox b{};
    for (int i = 0; i < 3; ++i) b.lo[i] = std::max(lo[i], o.lo[i]), b.hi[i] = std::min(hi[i], o.hi[i]);
    return b;
  }
  bool contains(const KeyBox& o) const {
    for (int i = 0; i < 3; ++i) {
      if (o.lo[i] < lo[i] || o.hi[i] > hi[i]) return false;
    }
    return true;
  }
};

KeyBox window_keys(const VoxelKey& c, const FlagMapConfig& f) {
  return {{std::int64_t{c.x} - f.half_extent_x, std::int64_t{c.y} - f.half_extent_y, std::int64_t{c.z} - f.half_extent_z},
          {std::int64_t{c.x} + f.half_extent_x, std::int64_t{c.y} + f.half_extent_y, std::int64_t{c.z} + f.half_extent_z}};
}

Rect node_rect(NodeKey k, double node_m) { return {k.x * node_m, k.y * node_m, (k.x + 1) * node_m, (k.y + 1) * node_m}; }

// The distance from a point to the nearest point of a node's square.
double distance_to(NodeKey k, double node_m, const Eigen::Vector2d& p) {
  const Rect r = node_rect(k, node_m);
  const double dx = std::max({r.x0 - p.x(), 0.0, p.x() - r.x1});
  const double dy = std::max({r.y0 - p.y(), 0.0, p.y() - r.y1});
  return std::hypot(dx, dy);
}

std::string node_name(const MapStore& store, NodeKey k) {
  return store.path().string() + ": node (" + std::to_string(k.x) + ", " + std::to_string(k.y) + ")";
}

// Waits until the writer has committed batch `index` (or the pipeline stops).
void wait_committed(const std::atomic<std::int64_t>& committed, std::int64_t index, const std::atomic<bool>& stop) {
  while (committed.load() < index && !stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
}

// Gives back a vector's unused capacity once most of it is unused: a node's whole PDB chunk
// passes through its `pending` list when the robot moves away, and the writer takes it a few
// batches later. Kept, that capacity was 40 MB of a 5-minute drive's heap (heaptrack).
template <typename T>
void release_slack(std::vector<T>& v) {
  if (v.capacity() > 64 && v.size() < v.capacity() / 4) std::vector<T>(v.begin(), v.end()).swap(v);
}

}  // namespace

TerrainPager::TerrainPager(TerrainBuilder& terrain, std::unique_ptr<MapStore> reader,
                           const std::atomic<std::int64_t>& committed, const std::atomic<bool>& stop,
                           PagingConfig config)
    : terrain_(terrain),
      reader_(std::move(reader)),
      committed_(committed),
      stop_(stop),
      config_(config),
      node_m_(kNodeCells * terrain.config().mesh.cell_size_m) {
  for (const NodeKey& k : reader_->node_keys()) known_[k];
  for (const NodeKey& k : reader_->ground_node_keys()) known_[k].ground = true;
}

std::vector<ColoredVoxel> TerrainPager::load(NodeKey key) {
  Known& known = known_[key];
  wait_committed(committed_, known.evicted_batch, stop_);
  std::vector<ColoredVoxel> voxels = reader_->voxels(key);
  const std::optional<Blob> colors = reader_->node_colors(key);
  std::function<void(GroundNode&)> set_colors;
  if (colors) {
    set_colors = [&](GroundNode& node) { decode_node_colors(*colors, node, node_name(*reader_, key)); };
  }
  terrain_.restore(voxels, false, set_colors);
  Resident& resident = resident_[key];
  for (const ColoredVoxel& v : voxels) resident.spans(v.key.z);
  ++stats_.nodes_loaded;
  if (const GroundNode* node = terrain_.mdb().find(key)) known.written_revision = node->revision;
  return voxels;
}

void TerrainPager::restore_bits(FlagMap& map, NodeKey key, const Resident& resident,
                                const std::vector<ColoredVoxel>* stored) {
  // What the store has up to the batch the writer last committed, and memory the newer ones.
  // (A node just read back has no newer ones: it was not resident.)
  const std::int64_t committed = committed_.load();
  std::vector<ColoredVoxel> read;
  if (stored == nullptr) {
    read = reader_->voxels(key, INT64_MAX, committed);
    stored = &read;
    ++stats_.restore_reads;
  }
  for (const ColoredVoxel& v : *stored) stats_.bits_restored += map.test_and_set(v.key) ? 1U : 0U;
  for (const auto& [batch, k] : resident.recent_keys) {
    if (batch > committed) stats_.bits_restored += map.test_and_set(k) ? 1U : 0U;
  }
}

bool TerrainPager::near(NodeKey key, const Eigen::Vector2d& robot_xy) const {
  return distance_to(key, node_m_, robot_xy) <= config_.near_m;
}

void TerrainPager::on_window_moved(FlagMap& map, const std::optional<VoxelKey>& previous_center) {
  const Rect window = window_rect(map.center(), map.config());
  // Nodes read back get their bits from what was read (one node's voxels in memory at a time).
  std::unordered_set<NodeKey, NodeKeyHash> loaded;
  for (const auto& [key, known] : known_) {
    if (resident_.contains(key) || !node_rect(key, node_m_).overlaps(window)) continue;
    const std::vector<ColoredVoxel> voxels = load(key);
    restore_bits(map, key, resident_.at(key), &voxels);
    loaded.insert(key);
  }
  // The resident nodes with voxels where the window has just come (which may have left it
  // before): where the node's voxels span, within the window now, is not all within the window
  // before. The window follows the robot's height too, so most moves also bring in a voxel
  // layer or two at the top or bottom; a node whose voxels lie between them, or one along the
  // window's sides, has nothing to restore.
  const KeyBox now = window_keys(map.center(), map.config());
  const std::optional<KeyBox> before =
      previous_center ? std::optional(window_keys(*previous_center, map.config())) : std::nullopt;
  for (const auto& [key, resident] : resident_) {
    if (loaded.contains(key) || resident.z_min > resident.z_max) continue;
    const KeyBox node{{std::int64_t{key.x} * kNodeCells, std::int64_t{key.y} * kNodeCells, resident.z_min},
                      {std::int64_t{key.x + 1} * kNodeCells, std::int64_t{key.y + 1} * kNodeCells, std::int64_t{resident.z_max} + 1}};
    const KeyBox inside = node.clipped(now);
    if (inside.empty() || (before && before->contains(inside))) continue;
    restore_bits(map, key, resident, nullptr);
  }
}

void TerrainPager::write_colors(const GroundNode& node, Known& known, std::int64_t stamp_ns, StoreBatch& out) {
  out.node_colors.push_back({node.key, encode_node_colors(node), node.created_ns});
  known.written_revision = node.revision;
  known.written_ns = stamp_ns;
}

void TerrainPager::after_batch(const FlagMap& map, const std::optional<Eigen::Vector2d>& robot_xy, std::int64_t index,
                               std::int64_t stamp_ns, StoreBatch& out) {
  out.voxels = terrain_.batch_voxels();
  for (const ColoredVoxel& v : out.voxels) {
    const NodeKey key = node_of(v.key);
    Known& known = known_[key];
    Resident& resident = resident_[key];  // a new node starts away from the robot: its chunk is paged below
    resident.recent_keys.emplace_back(index, v.key);
    resident.spans(v.key.z);
    if (v.cls == VoxelClass::kGround && !known.ground) {
      known.ground = true;
      out.new_nodes.push_back(key);
    }
  }
  const Rect keep = window_rect(map.center(), map.config()).grown(config_.evict_margin_m);
  const std::int64_t committed = committed_.load();
  std::vector<NodeKey> leaving;
  for (auto& [key, resident] : resident_) {
    const bool evict = !node_rect(key, node_m_).overlaps(keep);
    if (evict) leaving.push_back(key);
    std::erase_if(resident.recent_keys, [&](const auto& k) { return k.first <= committed; });
    release_slack(resident.recent_keys);
    // The PDB chunk follows the robot: in memory near it; away from it, this batch's voxels wait
    // in `pending` until the writer has them, and coming near, the chunk is the store's voxels
    // up to the last committed batch plus the pending ones after it.
    if (!resident.near) {
      if (const VoxelChunk* chunk = terrain_.pdb().find(key)) {
        for (const ColoredVoxel& v : chunk->voxels) resident.pending.emplace_back(index, v);
        terrain_.drop_nonground(key);
      }
      std::erase_if(resident.pending, [&](const auto& p) { return p.first <= committed; });
      release_slack(resident.pending);
    }
    if (robot_xy && !evict) {
      const double d = distance_to(key, node_m_, *robot_xy);
      if (!resident.near && d <= config_.near_m) {
        std::vector<ColoredVoxel> voxels = reader_->voxels(key, INT64_MAX, committed);
        for (const auto& [batch, v] : resident.pending) {
          if (batch > committed) voxels.push_back(v);
        }
        terrain_.load_nonground(voxels);
        resident.pending.clear();
        release_slack(resident.pending);
        resident.near = true;
      } else if (resident.near && d > config_.near_m + config_.evict_margin_m) {
        // Conservatively pending until this batch is committed: they may be newer than that.
        if (const VoxelChunk* chunk = terrain_.pdb().find(key)) {
          for (const ColoredVoxel& v : chunk->voxels) resident.pending.emplace_back(index, v);
        }
        terrain_.drop_nonground(key);
        resident.near = false;
      }
    }
    const GroundNode* node = terrain_.mdb().find(key);
    if (node == nullptr) continue;
    Known& known = known_[key];
    const bool due = known.written_ns == std::numeric_limits<std::int64_t>::min() ||
                     stamp_ns - known.written_ns >= config_.write_period_ns;
    if (node->revision > known.written_revision && (due || evict)) write_colors(*node, known, stamp_ns, out);
  }
  for (const NodeKey& key : leaving) {
    out.compact.push_back(key);
    terrain_.evict(key);
    resident_.erase(key);
    known_[key].evicted_batch = index;
    ++stats_.nodes_evicted;
  }
}

void TerrainPager::finish(StoreBatch& out) {
  for (const auto& [key, resident] : resident_) {
    const GroundNode* node = terrain_.mdb().find(key);
    if (node == nullptr) continue;
    Known& known = known_[key];
    if (node->revision > known.written_revision) write_colors(*node, known, out.stamp_ns, out);
  }
}

PagingStats TerrainPager::stats() const {
  PagingStats s = stats_;
  s.resident_nodes = resident_.size();
  for (const auto& [key, r] : resident_) {
    s.key_bytes += r.recent_keys.capacity() * sizeof(r.recent_keys[0]);
    s.pending_bytes += r.pending.capacity() * sizeof(r.pending[0]);
  }
  return s;
}

TexturePager::TexturePager(TextureDatabase& tdb, std::unique_ptr<MapStore> reader,
                           const std::atomic<std::int64_t>& committed, const std::atomic<bool>& stop,
                           std::atomic<std::size_t>& queued_bytes, PagingConfig config)
    : tdb_(tdb),
      reader_(std::move(reader)),
      committed_(committed),
      stop_(stop),
      queued_bytes_(queued_bytes),
      config_(config) {}

NodeTexture& TexturePager::texture(NodeKey key) {
  if (NodeTexture* t = tdb_.find(key)) return *t;
  if (const auto it = evicted_batch_.find(key); it != evicted_batch_.end()) wait_committed(committed_, it->second, stop_);
  if (std::optional<StoredTexture> stored = reader_->texture(key)) {
    NodeTexture t(key);
    t.texels = std::move(stored->texels);
    t.revision = stored->revision;
    t.updated_ns = stored->stamp_ns;
    written_[key] = {stored->revision, std::numeric_limits<std::int64_t>::min()};
    loaded_ += stored->revision > 0 ? 1U : 0U;  // not the blank texture of a new node
    return tdb_.insert(std::move(t));
  }
  return tdb_.get_or_create(key);
}

void TexturePager::write(const NodeTexture& t, StoreBatch& out) {
  out.textures.push_back({t.key, t.updated_ns, t.revision, std::make_shared<const std::vector<std::uint32_t>>(t.texels)});
  queued_bytes_ += t.texels.size() * sizeof(std::uint32_t);
  written_[t.key] = {t.revision, out.stamp_ns};
}

void TexturePager::after_batch(const Eigen::Vector2d& robot_xy, std::int64_t index, std::int64_t stamp_ns,
                               StoreBatch& out) {
  std::vector<NodeKey> leaving;
  for (const auto& [key, t] : tdb_.textures()) {
    const bool evict = distance_to(key, config_.node_size_m, robot_xy) > config_.texture_near_m + config_.evict_margin_m;
    if (evict) leaving.push_back(key);
    const Written& w = written_[key];
    const bool due = w.ns == std::numeric_limits<std::int64_t>::min() || stamp_ns - w.ns >= config_.write_period_ns;
    if (t.revision <= w.revision || !(due || evict)) continue;
    if (!evict && queued_bytes_.load() >= config_.max_texture_bytes_queued) {
      ++deferred_;  // still due at the next batch
      continue;
    }
    write(t, out);
  }
  for (const NodeKey& key : leaving) {
    tdb_.remove(key);
    evicted_batch_[key] = index;
    ++evicted_;
  }
}

void TexturePager::finish(StoreBatch& out) {
  for (const auto& [key, t] : tdb_.textures()) {
    if (t.revision > written_[key].revision) write(t, out);
  }
}

}  // namespace terrascope
