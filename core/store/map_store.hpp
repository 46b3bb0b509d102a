#pragma once
// The terrain store (docs/architecture.md §6): one SQLite file per map holding the geodetic anchor,
// the configuration, the trajectory (one pose per batch), every registered voxel (ground ones
// included) in per-node blocks (one per batch while the node is in memory, merged into one when
// it leaves), each node's color-mesh colors, and time-stamped
// versions of each node's texture. Heights are not stored: a node's mesh is its ground voxels
// replayed, so the mesh at any time t is the replay of the voxels first seen by t.
//
// One MapStore is one connection; use it from one thread. The writer (kWrite) runs in WAL
// mode with one transaction per write(); readers (kRead) may run beside it on other threads;
// kView opens a file read-only, also one on a read-only file system or without write
// permission (immutable). A writer closed cleanly leaves the file in rollback-journal mode,
// so a closed map is one self-contained file.
//
// Every failure is a StoreError that names the file and what failed: a file that is not a
// map, is damaged, comes from a newer schema, cannot be written, or a full disk. A failed
// write() rolls back that batch only; everything committed before stays.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/base/error.hpp"
#include "core/geometry/geodesy.hpp"
#include "core/geometry/node_key.hpp"
#include "core/store/store_codec.hpp"
#include "core/terrain/voxel_map.hpp"

namespace terrascope {

class StoreError : public Error {
 public:
  using Error::Error;
};

enum class MapOpen : std::uint8_t {
  kWrite,  // create the file, or continue the map it holds
  kRead,   // an existing map, read beside a writer
  kView,   // an existing map, read-only (works on read-only files)
};

inline constexpr int kMapSchemaVersion = 2;

// Deletes a map file with its SQLite companions (-wal, -shm, -journal); what is not there is
// no error.
void remove_map_files(const std::filesystem::path& path);

struct StoredTexture {
  NodeKey key;
  std::int64_t stamp_ns = 0;  // the time of the images of its last change
  std::uint64_t revision = 0;
  std::vector<std::uint32_t> texels;
};

// What one pipeline batch adds to the map, written in one transaction.
struct StoreBatch {
  std::int64_t index = 0;  // the map's batch number (continues across sessions)
  bool is_batch = true;    // false: a flush at the end (colors, textures) that adds no batch
  std::int64_t stamp_ns = 0;
  std::optional<Eigen::Isometry3d> T_world_lidar;
  std::optional<Geodetic> anchor;    // the map's anchor, with the first batch that knows it
  std::vector<ColoredVoxel> voxels;  // the batch's new voxels, ground and nonground
  struct NodeColors {
    NodeKey key;
    Blob colors;  // encode_node_colors()
    std::int64_t created_ns = 0;
  };
  std::vector<NodeColors> node_colors;
  struct Texture {
    NodeKey key;
    std::int64_t stamp_ns = 0;
    std::uint64_t revision = 0;
    std::shared_ptr<const std::vector<std::uint32_t>> texels;
  };
  std::vector<Texture> textures;
  // Nodes that left memory with this batch: their voxel blocks (one per batch that touched
  // them) up to this batch are merged, so that reading a node back costs a few rows, not
  // hundreds. The writer queues the merges and spreads them over its next writes.
  std::vector<NodeKey> compact;
  // Nodes whose first voxels this batch brings: in a textured map each gets a texture row now
  // (all unmapped unless `textures` has it), so that every node of the map has one.
  std::vector<NodeKey> new_nodes;
};

// Where one write() spent its time (ms), to find what stalls the writer.
struct StoreWriteTimes {
  double voxels_ms = 0.0;    // the batch row and its voxel blocks
  double compact_ms = 0.0;   // merging the blocks of the nodes that left memory
  double colors_ms = 0.0;    // node colors
  double textures_ms = 0.0;  // encoding and writing textures
  double commit_ms = 0.0;    // COMMIT, with the WAL checkpoint SQLite runs in it
  std::size_t compacted_nodes = 0, compacted_voxels = 0;
};

struct BatchPose {
  std::int64_t index = 0;
  std::int64_t session = 0;
  std::int64_t stamp_ns = 0;
  std::optional<Eigen::Isometry3d> T_world_lidar;
};

struct MapInfo {
  int schema_version = 0;
  std::int64_t sessions = 0;
  std::int64_t batches = 0;
  std::int64_t first_ns = 0, last_ns = 0;
  std::int64_t voxels = 0, ground_voxels = 0;
  std::int64_t nodes = 0;  // nodes with voxels
  std::int64_t textures = 0, texture_versions = 0;  // nodes with a texture; all stored versions
  NodeKey min_node, max_node;
  double path_length_m = 0.0;  // along the batch poses
  std::int64_t file_bytes = 0;
  std::int64_t voxel_bytes = 0, color_bytes = 0;
  std::int64_t latest_texture_bytes = 0, older_texture_bytes = 0;
  std::optional<Geodetic> anchor;
};

struct VerifyReport {
  std::vector<std::string> problems;  // empty: the map is sound
  std::int64_t voxels_checked = 0;
  std::int64_t textures_checked = 0;
  bool ok() const { return problems.empty(); }
};

// How a kWrite store writes (the settings of its writer; readers ignore them).
// How far a commit reaches (SQLite's `synchronous`, in WAL mode). kNormal: a batch reported
// durable survives a crash of the process (kill -9), but a power loss or an operating-system crash
// may take the batches since the last checkpoint (the log is synced only then). kFull: every
// commit is synced, so every batch reported durable survives a power loss too.
enum class Durability : std::uint8_t { kNormal, kFull };

struct MapWriteConfig {
  Durability durability = Durability::kNormal;
  // Texture versions: a texture write replaces the node's latest version when that one began
  // less than `texture_version_period_ns` before; otherwise it starts a new version (≤ 1
  // version per node per period).
  std::int64_t texture_version_period_ns = 5'000'000'000;
  TextureCodec texture_codec = TextureCodec::kZstd;
  // Block merges (StoreBatch::compact) wait in a queue; each write() takes merges from it until
  // it has spent this long on them (at least one), a write that is no batch (the final flush)
  // all of them. A column of nodes leaving memory at once merged in one write was 0.4–0.7 s.
  double compaction_budget_ms = 10.0;
};

class MapStore {
 public:
  MapStore(const std::filesystem::path& path, MapOpen mode, MapWriteConfig write = {});
  ~MapStore();
  MapStore(const MapStore&) = delete;
  MapStore& operator=(const MapStore&) = delete;

  const std::filesystem::path& path() const { return path_; }

  // Text settings (the anchor, the configuration…); kWrite only for set_meta().
  std::optional<std::string> meta(const std::string& key) const;
  void set_meta(const std::string& key, const std::string& value);
  std::optional<Geodetic> anchor() const;
  void set_anchor(const Geodetic& anchor);
  // Starts a session (a build run) and returns its number.
  std::int64_t begin_session(const std::string& source);

  std::size_t compactions_queued() const;  // block merges still waiting (MapWriteConfig)
  StoreWriteTimes write(const StoreBatch& batch);

  std::int64_t next_batch_index() const;
  // The newest first-seen time of the voxels of batches up to `batch` (the batch's time where a
  // map from schema 1 has none): the voxels first seen by then are exactly those batches'.
  std::int64_t last_voxel_ns_through(std::int64_t batch) const;
  std::vector<NodeKey> node_keys() const;         // every node with voxels
  std::vector<NodeKey> ground_node_keys() const;  // every node with ground voxels
  // The node's voxels first seen at or before `at_ns` (and registered by batch `max_batch`),
  // in registration order.
  std::vector<ColoredVoxel> voxels(NodeKey key, std::int64_t at_ns = INT64_MAX, std::int64_t max_batch = INT64_MAX) const;
  std::optional<Blob> node_colors(NodeKey key) const;
  // The node's texture as it was at `at_ns`: the newest version stamped at or before it.
  std::optional<StoredTexture> texture(NodeKey key, std::int64_t at_ns = INT64_MAX) const;
  std::vector<BatchPose> trajectory() const;
  // The newest batch stamped at or before `at_ns`, if any.
  std::optional<BatchPose> batch_at(std::int64_t at_ns) const;

  MapInfo info() const;
  // PRAGMA integrity_check, every blob decodes, no voxel key twice, every texture of a node
  // with voxels, batches in time order.
  VerifyReport verify() const;

 private:
  struct Impl;
  std::filesystem::path path_;
  std::unique_ptr<Impl> impl_;
  MapWriteConfig write_config_;
};

}  // namespace terrascope
