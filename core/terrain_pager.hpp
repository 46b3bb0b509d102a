#pragma once
// Paging between memory and the terrain store (ARCHITECTURE.md §6). Resident are the nodes
// (MDB node and PDB chunk together) that meet the flag-map window; a node is evicted once it
// lies more than `evict_margin_m` outside the window (hysteresis: the window moves in 12.8 m
// steps, so a node at the edge is not evicted and reloaded at every step) and read back as
// soon as the window meets it again. When the window moves, the bits of the stored voxels that
// come into it are set again, so driving over mapped ground adds no duplicate voxels; the
// revisited nodes keep their mesh, colors and textures, which new observations refine.
//
// Textures page on the texture thread (TexturePager): resident are those within
// `texture_keep_m` of the robot — the texturing range plus a margin.
//
// Writes are asynchronous: an evicted node stays in a limbo, from which it is read back,
// until the writer has committed the batch that evicted it.

#include <atomic>
#include <cstdint>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <unordered_map>
#include <unordered_set>

#include <Eigen/Core>

#include "core/flag_map.hpp"
#include "core/map_store.hpp"
#include "core/node_texture.hpp"
#include "core/terrain_builder.hpp"

namespace terrascope {

struct PagingConfig {
  double node_size_m = 12.8;  // 128 cells of the MDB's cell size
  double evict_margin_m = 12.8;
  double texture_keep_m = 45.0;                   // the texturing range (30 m) + a node
  std::int64_t write_period_ns = 1'000'000'000;  // a changed node's colors / texture at most this often
};

struct PagingStats {
  std::size_t resident_nodes = 0;
  std::size_t resident_textures = 0;
  std::size_t nodes_loaded = 0;  // totals
  std::size_t nodes_evicted = 0;
  std::size_t textures_loaded = 0;
  std::size_t textures_evicted = 0;
  std::size_t bits_restored = 0;  // flag-map bits set again from stored voxels
};

class TerrainPager {
 public:
  // `reader` is a kRead connection to the map the writer writes; `committed` the writer's last
  // committed batch index.
  TerrainPager(TerrainBuilder& terrain, std::unique_ptr<MapStore> reader, const std::atomic<std::int64_t>& committed,
               PagingConfig config = {});

  // Registration's window-moved hook: pages nodes in and restores their flag-map bits.
  void on_window_moved(FlagMap& map, const std::optional<VoxelKey>& previous_center);
  // After the terrain stage added batch `index`: its voxels, the node colors due and the
  // evictions go into `out`.
  void after_batch(const FlagMap& map, std::int64_t index, std::int64_t stamp_ns, StoreBatch& out);
  // At the end: every changed node's colors.
  void finish(StoreBatch& out);

  PagingStats stats() const;

 private:
  struct Evicted {
    std::int64_t batch;
    std::vector<ColoredVoxel> voxels;
    std::optional<Blob> colors;
  };
  struct Known {
    bool ground = false;       // the node has ground voxels (stored or in memory)
    std::uint64_t written_revision = 0;  // the MDB node revision whose colors were last written
    std::int64_t written_ns = std::numeric_limits<std::int64_t>::min();
  };
  void load(NodeKey key);
  void write_colors(const GroundNode& node, Known& known, std::int64_t stamp_ns, StoreBatch& out);

  TerrainBuilder& terrain_;
  std::unique_ptr<MapStore> reader_;
  const std::atomic<std::int64_t>& committed_;
  PagingConfig config_;
  double node_m_;
  std::unordered_map<NodeKey, Known, NodeKeyHash> known_;
  std::unordered_set<NodeKey, NodeKeyHash> resident_;
  std::unordered_map<NodeKey, Evicted, NodeKeyHash> limbo_;
  PagingStats stats_;
};

class TexturePager {
 public:
  TexturePager(TextureDatabase& tdb, std::unique_ptr<MapStore> reader, const std::atomic<std::int64_t>& committed,
               PagingConfig config = {});

  // The texture of a node the painter is about to paint: resident, from the limbo or the
  // store, or a new one.
  NodeTexture& texture(NodeKey key);
  // After batch `index` was painted: the textures due and the evicted ones go into `out`.
  void after_batch(const Eigen::Vector2d& robot_xy, std::int64_t index, std::int64_t stamp_ns, StoreBatch& out);
  void finish(StoreBatch& out);
  std::size_t loaded() const { return loaded_; }
  std::size_t evicted() const { return evicted_; }

 private:
  struct Written {
    std::uint64_t revision = 0;
    std::int64_t ns = std::numeric_limits<std::int64_t>::min();
  };
  void write(const NodeTexture& t, StoreBatch& out);

  TextureDatabase& tdb_;
  std::unique_ptr<MapStore> reader_;
  const std::atomic<std::int64_t>& committed_;
  PagingConfig config_;
  std::unordered_map<NodeKey, Written, NodeKeyHash> written_;
  std::unordered_map<NodeKey, std::pair<std::int64_t, NodeTexture>, NodeKeyHash> limbo_;
  std::size_t loaded_ = 0, evicted_ = 0;
};

}  // namespace terrascope
