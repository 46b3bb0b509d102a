// MapStore::write: one batch in one transaction (its row, voxel blocks, block merges, node
// colors, textures), and the size-tiered merge of a node's blocks.

#include <algorithm>
#include <chrono>
#include <limits>
#include <map>

#include "core/store/map_store.hpp"
#include "core/store/map_store_impl.hpp"

namespace terrascope {
namespace {

using map_store_detail::Statement;

// Where write() spends its time: each call adds the time since the last one to `into` (ms).
class Lap {
 public:
  void operator()(double& into) {
    const auto now = std::chrono::steady_clock::now();
    into += std::chrono::duration<double, std::milli>(now - last_).count();
    last_ = now;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

// The newest first-seen time of the batch's voxels (column `column`; null without voxels).
void bind_last_voxel_ns(Statement& s, int column, const std::vector<ColoredVoxel>& voxels) {
  if (voxels.empty()) {
    s.bind_null(column);
    return;
  }
  std::int64_t last = voxels.front().stamp_ns;
  for (const ColoredVoxel& v : voxels) last = std::max(last, v.stamp_ns);
  s.bind(column, last);
}

// The pose as position and quaternion (columns 5–11; nulls without a pose).
void bind_pose(Statement& s, const std::optional<Eigen::Isometry3d>& T_world_lidar) {
  if (T_world_lidar) {
    const Eigen::Vector3d t = T_world_lidar->translation();
    const Eigen::Quaterniond q(T_world_lidar->linear());
    s.bind(5, t.x()).bind(6, t.y()).bind(7, t.z()).bind(8, q.w()).bind(9, q.x()).bind(10, q.y()).bind(11, q.z());
  } else {
    for (int i = 5; i <= 11; ++i) s.bind_null(i);
  }
}

}  // namespace

StoreWriteTimes MapStore::write(const StoreBatch& batch) {
  if (impl_->mode != MapOpen::kWrite) throw StoreError(impl_->where + ": opened for reading only");
  StoreWriteTimes times;
  Lap lap;
  impl_->exec("BEGIN IMMEDIATE", "starting a batch");
  try {
    // 1. The anchor, the batch row and the batch's voxels, one block per node.
    if (batch.anchor) set_anchor(*batch.anchor);
    if (batch.is_batch) impl_->insert_batch(batch);
    if (!batch.voxels.empty()) impl_->insert_voxel_blocks(batch);
    lap(times.voxels_ms);
    // 2. Block merges: the nodes that left memory join the queue; merges are taken from it.
    impl_->queue_compactions(batch);
    impl_->run_compactions(batch.is_batch, write_config_.compaction_budget_ms, times);
    lap(times.compact_ms);
    // 3. Node colors.
    if (!batch.node_colors.empty()) impl_->write_node_colors(batch);
    lap(times.colors_ms);
    // 4. Textures, and a blank one for each new node of a textured map.
    if (!batch.textures.empty() || !batch.new_nodes.empty()) {
      const auto written = impl_->write_textures(batch, write_config_);
      if (!batch.new_nodes.empty() && meta("textures") == "on") {
        impl_->write_blank_textures(batch, written, write_config_);
      }
    }
    lap(times.textures_ms);
    // 5. Commit.
    impl_->exec("COMMIT", "committing a batch");
    lap(times.commit_ms);
  } catch (const StoreError& e) {
    sqlite3_exec(impl_->db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw StoreError(std::string(e.what()) + "; batch " + std::to_string(batch.index) +
                     " was not written, the map keeps every batch before it");
  } catch (...) {
    sqlite3_exec(impl_->db, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
  return times;
}

std::size_t MapStore::compactions_queued() const { return impl_->compactions.size(); }

void MapStore::Impl::insert_batch(const StoreBatch& batch) {
  Statement& s = cached(
      "INSERT INTO batches(idx, session, stamp_ns, voxels, px, py, pz, qw, qx, qy, qz, last_voxel_ns)"
      " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  s.bind(1, batch.index).bind(2, session).bind(3, batch.stamp_ns);
  s.bind(4, static_cast<std::int64_t>(batch.voxels.size()));
  bind_last_voxel_ns(s, 12, batch.voxels);
  bind_pose(s, batch.T_world_lidar);
  s.run();
}

void MapStore::Impl::insert_voxel_blocks(const StoreBatch& batch) {
  // One block per node: the batch's voxels grouped by node, in registration order.
  std::map<NodeKey, std::vector<ColoredVoxel>> by_node;
  for (const ColoredVoxel& v : batch.voxels) by_node[node_of(v.key)].push_back(v);
  Statement& s = cached(
      "INSERT INTO voxel_blocks(node_x, node_y, batch, first_ns, count, ground, data) VALUES (?, ?, ?, ?, ?, ?, ?)");
  for (const auto& [key, voxels] : by_node) {
    std::int64_t first = std::numeric_limits<std::int64_t>::max();
    std::int64_t ground = 0;
    for (const ColoredVoxel& v : voxels) {
      first = std::min(first, v.stamp_ns);
      ground += v.cls == VoxelClass::kGround ? 1 : 0;
    }
    const Blob data = encode_voxels(voxels);
    s.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, batch.index).bind(4, first);
    s.bind(5, static_cast<std::int64_t>(voxels.size())).bind(6, ground).bind(7, data);
    s.run();
  }
}

void MapStore::Impl::queue_compactions(const StoreBatch& batch) {
  for (const NodeKey& key : batch.compact) {
    const auto queued =
        std::find_if(compactions.begin(), compactions.end(), [&](const auto& c) { return c.first == key; });
    if (queued != compactions.end()) {
      queued->second = batch.index;
    } else {
      compactions.emplace_back(key, batch.index);
    }
  }
}

void MapStore::Impl::run_compactions(bool is_batch, double budget_ms, StoreWriteTimes& times) {
  // If this write fails, the merges it took are lost with it: the blocks stay as they were.
  const auto t_compact = std::chrono::steady_clock::now();
  while (!compactions.empty()) {
    const auto [key, through] = compactions.front();
    compactions.pop_front();
    const std::size_t merged = compact_node(key, through);
    times.compacted_nodes += merged > 0 ? 1 : 0;
    times.compacted_voxels += merged;
    const double spent = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_compact).count();
    if (is_batch && spent >= budget_ms) break;
  }
}

// Size-tiered: the newest blocks up to `through` are merged, and older ones with them while
// each is no larger than what is merged so far. A node read back and left again merges its
// new voxels (and the blocks of about their size), not all its voxels each time: its blocks
// grow in sizes like a binary counter's digits, a few per node, and a voxel is rewritten
// about log₂(visits) times. Blocks after `through` (the node came back while the merge waited)
// are left alone, so the merged block's batch is never newer than one a reader has seen
// committed before it read the node back.
std::size_t MapStore::Impl::compact_node(NodeKey key, std::int64_t through) {
  Statement& sizes = cached(
      "SELECT batch, count FROM voxel_blocks WHERE node_x = ? AND node_y = ? AND batch <= ? ORDER BY batch DESC");
  sizes.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, through);
  std::int64_t first_batch = 0, merged_count = 0, blocks = 0;
  while (sizes.step()) {
    const std::int64_t count = sizes.i64(1);
    if (count < 0 || count > kMaxVoxelsPerBlock) {  // a damaged row: left as it is, for verify to report
      sizes.reset();
      return 0;
    }
    // A merged block never holds more than a block may.
    if (blocks > 0 && (count > merged_count || merged_count + count > kMaxVoxelsPerBlock)) break;
    first_batch = sizes.i64(0);
    merged_count += count;
    ++blocks;
  }
  sizes.reset();
  if (blocks < 2) return 0;
  Statement& read = cached(
      "SELECT batch, first_ns, ground, data, count FROM voxel_blocks WHERE node_x = ? AND node_y = ? AND batch BETWEEN ? AND ?"
      " ORDER BY batch");
  read.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, first_batch).bind(4, through);
  std::vector<ColoredVoxel> voxels;
  voxels.reserve(static_cast<std::size_t>(merged_count));
  std::int64_t last_batch = 0, first_ns = std::numeric_limits<std::int64_t>::max(), ground = 0;
  try {
    while (read.step()) {
      last_batch = read.i64(0);
      first_ns = std::min(first_ns, read.i64(1));
      ground += read.i64(2);
      const std::vector<ColoredVoxel> block = decode_voxels(read.blob(3), read.i64(4), where + ": voxels of node (" +
                                                                             std::to_string(key.x) + ", " +
                                                                             std::to_string(key.y) + ")");
      voxels.insert(voxels.end(), block.begin(), block.end());
    }
  } catch (const ParseError&) {
    read.reset();
    return 0;  // a damaged block stays as it is, for verify to report
  }
  read.reset();
  Statement& erase = cached("DELETE FROM voxel_blocks WHERE node_x = ? AND node_y = ? AND batch BETWEEN ? AND ?");
  erase.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, first_batch).bind(4, through).run();
  Statement& insert = cached(
      "INSERT INTO voxel_blocks(node_x, node_y, batch, first_ns, count, ground, data) VALUES (?, ?, ?, ?, ?, ?, ?)");
  const Blob data = encode_voxels(voxels);
  insert.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, last_batch).bind(4, first_ns);
  insert.bind(5, static_cast<std::int64_t>(voxels.size())).bind(6, ground).bind(7, data).run();
  return voxels.size();
}

void MapStore::Impl::write_node_colors(const StoreBatch& batch) {
  Statement& s = cached(
      "INSERT INTO node_colors(node_x, node_y, created_ns, batch, data) VALUES (?, ?, ?, ?, ?)"
      " ON CONFLICT(node_x, node_y) DO UPDATE SET batch = excluded.batch, data = excluded.data");
  for (const StoreBatch::NodeColors& c : batch.node_colors) {
    s.bind(1, std::int64_t{c.key.x}).bind(2, std::int64_t{c.key.y}).bind(3, c.created_ns).bind(4, batch.index);
    s.bind(5, c.colors).run();
  }
}

std::unordered_set<NodeKey, NodeKeyHash> MapStore::Impl::write_textures(const StoreBatch& batch,
                                                                        const MapWriteConfig& config) {
  std::unordered_set<NodeKey, NodeKeyHash> written;
  for (const StoreBatch::Texture& t : batch.textures) {
    put_texture(t.key, t.stamp_ns, t.revision, encode_texture(*t.texels, config.texture_codec), config);
    written.insert(t.key);
  }
  return written;
}

void MapStore::Impl::write_blank_textures(const StoreBatch& batch,
                                          const std::unordered_set<NodeKey, NodeKeyHash>& written,
                                          const MapWriteConfig& config) {
  // The blank texture of a node no camera has seen yet: the same bytes every time.
  if (blank_texture.empty() || blank_codec != config.texture_codec) {
    blank_texture = encode_texture(std::vector<std::uint32_t>(kTextureTexels, 0U), config.texture_codec);
    blank_codec = config.texture_codec;
  }
  for (const NodeKey& key : batch.new_nodes) {
    if (!written.contains(key)) put_texture(key, batch.stamp_ns, 0, blank_texture, config);
  }
}

void MapStore::Impl::put_texture(NodeKey key, std::int64_t stamp, std::uint64_t revision, const Blob& data,
                                 const MapWriteConfig& config) {
  Statement& latest =
      cached("SELECT valid_from_ns FROM textures WHERE node_x = ? AND node_y = ? ORDER BY valid_from_ns DESC LIMIT 1");
  Statement& update = cached(
      "UPDATE textures SET stamp_ns = ?, revision = ?, codec = ?, data = ? WHERE node_x = ? AND node_y = ? AND "
      "valid_from_ns = ?");
  Statement& insert = cached(
      "INSERT OR REPLACE INTO textures(node_x, node_y, valid_from_ns, stamp_ns, revision, codec, data)"
      " VALUES (?, ?, ?, ?, ?, ?, ?)");
  latest.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y});
  const std::optional<std::int64_t> from = latest.step() ? std::optional(latest.i64(0)) : std::nullopt;
  latest.reset();
  const auto codec = static_cast<std::int64_t>(config.texture_codec);
  if (from && stamp >= *from && stamp - *from < config.texture_version_period_ns) {
    update.bind(1, stamp).bind(2, static_cast<std::int64_t>(revision)).bind(3, codec).bind(4, data);
    update.bind(5, std::int64_t{key.x}).bind(6, std::int64_t{key.y}).bind(7, *from).run();
  } else {
    insert.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, stamp).bind(4, stamp);
    insert.bind(5, static_cast<std::int64_t>(revision)).bind(6, codec).bind(7, data).run();
  }
}

}  // namespace terrascope
