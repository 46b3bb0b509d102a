#pragma once
// Paging between memory and the terrain store (docs/architecture.md §6).
//
// Resident are the nodes that meet the flag-map window: each one's MDB node (the mesh, needed
// by the ground segmentation and the texture jobs wherever new voxels may land). A node is
// evicted once it lies more than `evict_margin_m` outside the window (hysteresis: the window
// moves in 12.8 m steps, so a node at the edge is not evicted and reloaded at every step) and
// read back as soon as the window meets it again. When the window moves, the bits of the voxels
// that come into it are set again from their keys — read back from the store, plus those of the
// batches the writer has not committed yet, which memory keeps — so driving over mapped ground
// adds no duplicate voxels; a revisited node keeps its mesh, colors and texture, which new
// observations refine. (Memory kept every resident node's keys once, 4 bytes a voxel: 24 MB
// after 4 minutes of the simulator's loop and growing with each lap, as the map gets denser.)
//
// The voxels themselves are in the store: memory keeps the nonground voxels (the PDB chunks
// the occlusion test needs) only within `near_m` of the robot, and no ground voxel beyond its
// batch (TerrainConfig::keep_ground_voxels). Textures page on the texture thread
// (TexturePager): resident are those within `texture_near_m` of the robot, the texturing range.
//
// Writes are asynchronous: reading back a node evicted by a batch the writer has not yet
// committed waits for that commit (a few milliseconds; rare, thanks to the hysteresis).

#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include <Eigen/Core>

#include "core/terrain/flag_map.hpp"
#include "core/store/map_store.hpp"
#include "core/terrain/node_texture.hpp"
#include "core/terrain/terrain_builder.hpp"

namespace terrascope {

struct PagingConfig {
  double node_size_m = 12.8;  // 128 cells of the MDB's cell size
  double evict_margin_m = 12.8;
  // PDB voxels: the occlusion test's reach. It tests nodes in a camera's range (30 m), so the
  // texturing range + the cameras' offset is all it needs: on a 5-minute drive 32 m gave the same
  // occlusion counts, voxels and texels as 45 m with ~15 MB less heap.
  double near_m = 32.0;
  // Textures: the texturing range (TextureJob::range_m, 30 m from a camera) + the cameras' offset
  // from the LiDAR. A texture beyond it + `evict_margin_m` leaves memory (1 MiB each).
  double texture_near_m = 32.0;
  std::int64_t write_period_ns = 1'000'000'000;  // a changed node's colors / texture at most this often
  // A texture due for writing waits while the writer still has this many texture bytes to
  // write (an evicted texture never waits): a slow commit must not pile up 1 MiB copies.
  std::size_t max_texture_bytes_queued = std::size_t{16} << 20;
};

struct PagingStats {
  std::size_t resident_nodes = 0;
  std::size_t resident_textures = 0;
  std::size_t nodes_loaded = 0;  // totals
  std::size_t nodes_evicted = 0;
  std::size_t textures_loaded = 0;
  std::size_t textures_evicted = 0;
  std::size_t bits_restored = 0;  // flag-map bits set again from stored voxels
  std::size_t restore_reads = 0;  // total: resident nodes' voxels read from the store for that
  std::size_t texture_bytes_queued = 0;  // texture copies waiting for the writer, after this batch
  std::size_t textures_deferred = 0;     // total: due texture writes put off, the writer behind
  std::size_t key_bytes = 0;      // the keys of the batches the writer has not committed (capacity)
  std::size_t pending_bytes = 0;  // nonground voxels away from the robot the writer has not committed
};

class TerrainPager {
 public:
  // `reader` is a kRead connection to the map the writer writes; `committed` the writer's last
  // committed batch index; `failed` set when the writer will commit nothing more.
  TerrainPager(TerrainBuilder& terrain, std::unique_ptr<MapStore> reader, const std::atomic<std::int64_t>& committed,
               const std::atomic<bool>& failed, PagingConfig config = {});

  // Registration's window-moved hook: pages nodes in and restores their flag-map bits.
  void on_window_moved(FlagMap& map, const std::optional<VoxelKey>& previous_center);
  // After the terrain stage added batch `index`: its voxels and the node colors due go into
  // `out`; nodes leave memory, PDB chunks follow the robot (at `robot_xy`, when known).
  void after_batch(const FlagMap& map, const std::optional<Eigen::Vector2d>& robot_xy, std::int64_t index,
                   std::int64_t stamp_ns, StoreBatch& out);
  // At the end: every changed node's colors.
  void finish(StoreBatch& out);

  PagingStats stats() const;

 private:
  struct Resident {
    // The keys of the node's voxels from the batches the writer has not committed yet, with
    // their batch: the store has the rest.
    std::vector<std::pair<std::int64_t, VoxelKey>> recent_keys;
    bool near = false;                // its PDB chunk is in memory
    // The voxel layers (key z) its voxels span: a window move that only brings in layers
    // above or below them has nothing of this node to restore.
    std::int32_t z_min = std::numeric_limits<std::int32_t>::max();
    std::int32_t z_max = std::numeric_limits<std::int32_t>::min();
    void spans(std::int32_t z) { z_min = std::min(z_min, z), z_max = std::max(z_max, z); }
    // While not near: its nonground voxels of the batches the writer has not committed yet.
    std::vector<std::pair<std::int64_t, ColoredVoxel>> pending;
  };
  struct Known {
    bool ground = false;                 // the node has ground voxels (stored or in memory)
    std::uint64_t written_revision = 0;  // the MDB node revision whose colors were last written
    std::int64_t written_ns = std::numeric_limits<std::int64_t>::min();
    std::int64_t evicted_batch = -1;     // the batch that last evicted it
  };
  // Reads the node back; returns its voxels.
  std::vector<ColoredVoxel> load(NodeKey key);
  // Sets the flag-map bits of every voxel of a resident node (`stored`: its voxels in the store,
  // when just read).
  void restore_bits(FlagMap& map, NodeKey key, const Resident& resident, const std::vector<ColoredVoxel>* stored);
  void write_colors(const GroundNode& node, Known& known, std::int64_t stamp_ns, StoreBatch& out);
  bool near(NodeKey key, const Eigen::Vector2d& robot_xy) const;

  TerrainBuilder& terrain_;
  std::unique_ptr<MapStore> reader_;
  const std::atomic<std::int64_t>& committed_;
  const std::atomic<bool>& stop_;
  PagingConfig config_;
  double node_m_;
  std::unordered_map<NodeKey, Known, NodeKeyHash> known_;
  std::unordered_map<NodeKey, Resident, NodeKeyHash> resident_;
  PagingStats stats_;
};

class TexturePager {
 public:
  // `queued_bytes`: the texels of the textures handed to the writer that it has not yet written
  // (the writer subtracts what it wrote).
  TexturePager(TextureDatabase& tdb, std::unique_ptr<MapStore> reader, const std::atomic<std::int64_t>& committed,
               const std::atomic<bool>& failed, std::atomic<std::size_t>& queued_bytes, PagingConfig config = {});

  // The texture of a node the painter is about to paint: resident, from the store, or a new one.
  NodeTexture& texture(NodeKey key);
  // After batch `index` was painted: the textures due and the evicted ones go into `out`.
  void after_batch(const Eigen::Vector2d& robot_xy, std::int64_t index, std::int64_t stamp_ns, StoreBatch& out);
  void finish(StoreBatch& out);
  std::size_t loaded() const { return loaded_; }
  std::size_t evicted() const { return evicted_; }
  std::size_t deferred() const { return deferred_; }

 private:
  struct Written {
    std::uint64_t revision = 0;
    std::int64_t ns = std::numeric_limits<std::int64_t>::min();
  };
  void write(const NodeTexture& t, StoreBatch& out);

  TextureDatabase& tdb_;
  std::unique_ptr<MapStore> reader_;
  const std::atomic<std::int64_t>& committed_;
  const std::atomic<bool>& stop_;
  std::atomic<std::size_t>& queued_bytes_;
  PagingConfig config_;
  std::unordered_map<NodeKey, Written, NodeKeyHash> written_;
  std::unordered_map<NodeKey, std::int64_t, NodeKeyHash> evicted_batch_;
  std::size_t loaded_ = 0, evicted_ = 0, deferred_ = 0;
};

}  // namespace terrascope
