// MapStore::info() (what a map holds) and MapStore::verify() (whether it is sound).

#include <algorithm>
#include <span>
#include <unordered_map>
#include <unordered_set>

#include "core/store/map_store.hpp"
#include "core/store/map_store_impl.hpp"

namespace terrascope {
namespace {

using map_store_detail::Statement;
using GroundByNode = std::unordered_map<NodeKey, std::int64_t, NodeKeyHash>;
using NodeSet = std::unordered_set<NodeKey, NodeKeyHash>;

// PRAGMA integrity_check's lines other than "ok".
void check_integrity(Statement& s, VerifyReport& report) {
  while (s.step()) {
    const std::string line = s.text(0);
    if (line != "ok") report.problems.push_back("integrity_check: " + line);
  }
}

// One node's voxels: each in the node, no key twice. Returns the node's ground voxels.
std::int64_t check_node_voxels(NodeKey key, std::span<const ColoredVoxel> voxels, VerifyReport& report) {
  const std::string name = "node (" + std::to_string(key.x) + ", " + std::to_string(key.y) + ")";
  std::vector<VoxelKey> keys;
  keys.reserve(voxels.size());
  std::int64_t ground = 0;
  for (const ColoredVoxel& v : voxels) {
    if (node_of(v.key) != key) {
      report.problems.push_back(name + ": holds voxel (" + std::to_string(v.key.x) + ", " + std::to_string(v.key.y) +
                                ", " + std::to_string(v.key.z) + ") of another node");
    }
    keys.push_back(v.key);
    ground += v.cls == VoxelClass::kGround ? 1 : 0;
  }
  std::sort(keys.begin(), keys.end());
  const auto dup = std::adjacent_find(keys.begin(), keys.end());
  if (dup != keys.end()) {
    const auto count = keys.size() - static_cast<std::size_t>(std::unique(keys.begin(), keys.end()) - keys.begin());
    report.problems.push_back(name + ": " + std::to_string(count) + " duplicate voxel keys, e.g. (" +
                              std::to_string(dup->x) + ", " + std::to_string(dup->y) + ", " + std::to_string(dup->z) + ")");
  }
  return ground;
}

// Voxels, node by node (a key's node follows from the key): decodable, in their node, once.
// Returns the ground voxels of each node whose voxels decode.
GroundByNode check_voxels(const MapStore& store, VerifyReport& report) {
  GroundByNode ground_by_node;
  for (const NodeKey& key : store.node_keys()) {
    std::vector<ColoredVoxel> voxels;
    try {
      voxels = store.voxels(key);
    } catch (const Error& e) {
      report.problems.push_back(e.what());
      continue;
    }
    const std::int64_t ground = check_node_voxels(key, voxels, report);
    report.voxels_checked += static_cast<std::int64_t>(voxels.size());
    ground_by_node[key] = ground;
  }
  return ground_by_node;
}

// Textures (the rows of `s`): each decodes and belongs to a node with voxels. Returns the nodes
// with a texture.
NodeSet check_textures(Statement& s, const GroundByNode& ground_by_node, VerifyReport& report) {
  NodeSet textured;
  while (s.step()) {
    const NodeKey key{static_cast<std::int32_t>(s.i64(0)), static_cast<std::int32_t>(s.i64(1))};
    const std::string name = "texture of node (" + std::to_string(key.x) + ", " + std::to_string(key.y) + ") from " +
                             std::to_string(s.i64(2)) + " ns";
    try {
      decode_texture(s.blob(4), static_cast<TextureCodec>(s.i64(3)), name);
    } catch (const Error& e) {
      report.problems.push_back(e.what());
    }
    if (!ground_by_node.contains(key)) report.problems.push_back(name + ": its node has no voxels");
    textured.insert(key);
    ++report.textures_checked;
  }
  return textured;
}

// In a textured map every node with ground has a texture.
void check_ground_textured(const GroundByNode& ground_by_node, const NodeSet& textured, VerifyReport& report) {
  std::size_t missing = 0;
  for (const auto& [key, ground] : ground_by_node) missing += ground > 0 && !textured.contains(key) ? 1U : 0U;
  if (missing > 0) report.problems.push_back(std::to_string(missing) + " nodes with ground have no texture");
}

// What the rows mean, beyond their bytes: each check a query counting the rows that break it.
struct MeaningCheck {
  const char* query;
  const char* problem;  // after the count
};
// A node index is in range when its voxel keys fit an int32 (node × 128 cells); a position within
// 10,000 km of the anchor; an attitude a unit quaternion (±0.001).
constexpr MeaningCheck kMeaningChecks[] = {
    {"SELECT count(*) FROM batches WHERE px IS NOT NULL AND NOT (abs(px) < 1e7 AND abs(py) < 1e7 AND abs(pz) < 1e7"
     " AND abs(qw * qw + qx * qx + qy * qy + qz * qz - 1) < 1e-3)",
     " batches with a pose that is no pose (a position beyond 10,000 km or not a number, or no unit quaternion)"},
    {"SELECT count(*) FROM voxel_blocks WHERE abs(node_x) > 16777216 OR abs(node_y) > 16777216",
     " voxel blocks with a node index out of range"},
    {"SELECT count(*) FROM textures WHERE abs(node_x) > 16777216 OR abs(node_y) > 16777216",
     " textures with a node index out of range"},
    {"SELECT count(*) FROM voxel_blocks WHERE count < 0 OR ground < 0 OR ground > count",
     " voxel blocks whose voxel or ground count is impossible"},
    {"SELECT count(*) FROM batches WHERE voxels < 0", " batches with a negative voxel count"},
};

}  // namespace

MapInfo MapStore::info() const {
  MapInfo info;
  info.schema_version = static_cast<int>(impl_->scalar("PRAGMA user_version"));
  info.sessions = impl_->scalar("SELECT count(*) FROM sessions");
  info.batches = impl_->scalar("SELECT count(*) FROM batches");
  info.first_ns = impl_->scalar("SELECT min(stamp_ns) FROM batches");
  info.last_ns = impl_->scalar("SELECT max(stamp_ns) FROM batches");
  info.voxels = impl_->scalar("SELECT sum(count) FROM voxel_blocks");
  info.ground_voxels = impl_->scalar("SELECT sum(ground) FROM voxel_blocks");
  info.nodes = impl_->scalar("SELECT count(*) FROM (SELECT DISTINCT node_x, node_y FROM voxel_blocks)");
  info.textures = impl_->scalar("SELECT count(*) FROM (SELECT DISTINCT node_x, node_y FROM textures)");
  info.texture_versions = impl_->scalar("SELECT count(*) FROM textures");
  info.voxel_bytes = impl_->scalar("SELECT sum(length(data)) FROM voxel_blocks");
  info.color_bytes = impl_->scalar("SELECT sum(length(data)) FROM node_colors");
  const std::int64_t texture_bytes = impl_->scalar("SELECT sum(length(data)) FROM textures");
  info.latest_texture_bytes = impl_->scalar(
      "SELECT sum(length(t.data)) FROM textures t JOIN (SELECT node_x, node_y, max(valid_from_ns) AS v FROM textures"
      " GROUP BY node_x, node_y) l ON t.node_x = l.node_x AND t.node_y = l.node_y AND t.valid_from_ns = l.v");
  info.older_texture_bytes = texture_bytes - info.latest_texture_bytes;
  info.file_bytes = impl_->scalar("SELECT page_count * page_size FROM pragma_page_count(), pragma_page_size()");
  {
    Statement s = impl_->prepare("SELECT min(node_x), min(node_y), max(node_x), max(node_y) FROM voxel_blocks");
    if (s.step() && !s.null(0)) {
      info.min_node = {static_cast<std::int32_t>(s.i64(0)), static_cast<std::int32_t>(s.i64(1))};
      info.max_node = {static_cast<std::int32_t>(s.i64(2)), static_cast<std::int32_t>(s.i64(3))};
    }
  }
  std::optional<Eigen::Vector3d> last;
  std::int64_t session = -1;
  for (const BatchPose& p : trajectory()) {
    if (!p.T_world_lidar) continue;
    const Eigen::Vector3d t = p.T_world_lidar->translation();
    if (last && p.session == session) info.path_length_m += (t - *last).norm();  // sessions drive separately
    last = t;
    session = p.session;
  }
  info.anchor = anchor();
  return info;
}

VerifyReport MapStore::verify() const {
  VerifyReport report;
  {
    Statement s = impl_->prepare("PRAGMA integrity_check");
    check_integrity(s, report);
  }
  if (!report.ok()) return report;  // the rest would read damaged pages

  try {
    static_cast<void>(anchor());  // StoreError when it does not parse or is not on Earth
  } catch (const StoreError& e) {
    report.problems.push_back(e.what());
  }
  for (const MeaningCheck& c : kMeaningChecks) {
    Statement s = impl_->prepare(c.query);
    if (s.step() && s.i64(0) > 0) report.problems.push_back(std::to_string(s.i64(0)) + c.problem);
  }
  const GroundByNode ground_by_node = check_voxels(*this, report);
  {
    Statement s = impl_->prepare("SELECT node_x, node_y, valid_from_ns, codec, data FROM textures");
    const NodeSet textured = check_textures(s, ground_by_node, report);
    if (meta("textures") == "on") check_ground_textured(ground_by_node, textured, report);
  }
  {
    Statement s = impl_->prepare("SELECT count(*) FROM node_colors c WHERE NOT EXISTS (SELECT 1 FROM voxel_blocks v"
                                 " WHERE v.node_x = c.node_x AND v.node_y = c.node_y)");
    if (s.step() && s.i64(0) > 0) report.problems.push_back(std::to_string(s.i64(0)) + " node colors without voxels");
  }
  {
    Statement s = impl_->prepare(
        "SELECT count(*) FROM batches a JOIN batches b ON b.idx = a.idx + 1 AND b.session = a.session"
        " WHERE b.stamp_ns < a.stamp_ns");
    if (s.step() && s.i64(0) > 0) report.problems.push_back(std::to_string(s.i64(0)) + " batches out of time order");
  }
  return report;
}

}  // namespace terrascope
