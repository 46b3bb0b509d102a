// MapStore's readers: batches and the trajectory, node keys, a node's voxels, colors and texture
// at a time.

#include <limits>

#include "core/store/map_store.hpp"
#include "core/store/map_store_impl.hpp"

namespace terrascope {
namespace {

using map_store_detail::Statement;

BatchPose read_pose(const Statement& s) {
  BatchPose p;
  p.index = s.i64(0);
  p.stamp_ns = s.i64(1);
  p.session = s.i64(9);
  if (!s.null(2)) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Eigen::Vector3d(s.f64(2), s.f64(3), s.f64(4));
    T.linear() = Eigen::Quaterniond(s.f64(5), s.f64(6), s.f64(7), s.f64(8)).normalized().toRotationMatrix();
    p.T_world_lidar = T;
  }
  return p;
}

}  // namespace

std::int64_t MapStore::last_voxel_ns_through(std::int64_t batch) const {
  Statement s = impl_->prepare("SELECT max(coalesce(last_voxel_ns, stamp_ns)) FROM batches WHERE idx <= ?");
  s.bind(1, batch);
  return s.step() && s.type(0) != SQLITE_NULL ? s.i64(0) : std::numeric_limits<std::int64_t>::min();
}

std::int64_t MapStore::next_batch_index() const { return impl_->scalar("SELECT max(idx) FROM batches", -1) + 1; }

std::vector<NodeKey> MapStore::node_keys() const {
  Statement s = impl_->prepare("SELECT DISTINCT node_x, node_y FROM voxel_blocks ORDER BY node_x, node_y");
  std::vector<NodeKey> keys;
  while (s.step()) keys.push_back({static_cast<std::int32_t>(s.i64(0)), static_cast<std::int32_t>(s.i64(1))});
  return keys;
}

std::vector<NodeKey> MapStore::ground_node_keys() const {
  Statement s = impl_->prepare("SELECT DISTINCT node_x, node_y FROM voxel_blocks WHERE ground > 0 ORDER BY node_x, node_y");
  std::vector<NodeKey> keys;
  while (s.step()) keys.push_back({static_cast<std::int32_t>(s.i64(0)), static_cast<std::int32_t>(s.i64(1))});
  return keys;
}

std::vector<ColoredVoxel> MapStore::voxels(NodeKey key, std::int64_t at_ns, std::int64_t max_batch) const {
  Statement s = impl_->prepare(
      "SELECT batch, count, data FROM voxel_blocks WHERE node_x = ? AND node_y = ? AND first_ns <= ? AND batch <= ?"
      " ORDER BY batch");
  s.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, at_ns).bind(4, max_batch);
  std::vector<ColoredVoxel> out;
  while (s.step()) {
    const std::vector<ColoredVoxel> block =
        decode_voxels(s.blob(2), s.i64(1), impl_->where + ": voxels of node (" + std::to_string(key.x) + ", " +
                                     std::to_string(key.y) + ") in batch " + std::to_string(s.i64(0)));
    for (const ColoredVoxel& v : block) {
      if (v.stamp_ns <= at_ns) out.push_back(v);
    }
  }
  return out;
}

std::optional<Blob> MapStore::node_colors(NodeKey key) const {
  Statement s = impl_->prepare("SELECT data FROM node_colors WHERE node_x = ? AND node_y = ?");
  s.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y});
  if (!s.step()) return std::nullopt;
  const auto b = s.blob(0);
  return Blob(b.begin(), b.end());
}

std::optional<StoredTexture> MapStore::texture(NodeKey key, std::int64_t at_ns) const {
  Statement s = impl_->prepare(
      "SELECT stamp_ns, revision, codec, data FROM textures WHERE node_x = ? AND node_y = ? AND stamp_ns <= ?"
      " ORDER BY stamp_ns DESC LIMIT 1");
  s.bind(1, std::int64_t{key.x}).bind(2, std::int64_t{key.y}).bind(3, at_ns);
  if (!s.step()) return std::nullopt;
  StoredTexture t;
  t.key = key;
  t.stamp_ns = s.i64(0);
  t.revision = static_cast<std::uint64_t>(s.i64(1));
  t.texels = decode_texture(s.blob(3), static_cast<TextureCodec>(s.i64(2)),
                            impl_->where + ": texture of node (" + std::to_string(key.x) + ", " + std::to_string(key.y) + ")");
  return t;
}

std::vector<BatchPose> MapStore::trajectory() const {
  Statement s = impl_->prepare("SELECT idx, stamp_ns, px, py, pz, qw, qx, qy, qz, session FROM batches ORDER BY idx");
  std::vector<BatchPose> out;
  while (s.step()) out.push_back(read_pose(s));
  return out;
}

std::optional<BatchPose> MapStore::batch_at(std::int64_t at_ns) const {
  Statement s = impl_->prepare(
      "SELECT idx, stamp_ns, px, py, pz, qw, qx, qy, qz, session FROM batches WHERE stamp_ns <= ? ORDER BY stamp_ns DESC, idx DESC "
      "LIMIT 1");
  s.bind(1, at_ns);
  if (!s.step()) return std::nullopt;
  return read_pose(s);
}

}  // namespace terrascope
