#pragma once
// The terrain stage of the pipeline: a batch's new voxels → ground segmentation → PDB
// (nonground voxels) and MDB (ground nodes) → colors from the camera images for what each
// camera really sees (Embree occlusion against the PDB voxels and the ground mesh) → the color
// mesh (the paper's baseline: one color per MDB vertex, refreshed whenever a camera sees it
// better) and texture jobs for the nodes the cameras see (painted into the TDB by the
// pipeline's texture stage).

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

#include "core/base/error.hpp"
#include "core/terrain/ground_mesh.hpp"
#include "core/terrain/ground_segmentation.hpp"
#include "core/terrain/image_colorizer.hpp"
#include "core/terrain/occlusion_scene.hpp"
#include "core/terrain/texture_job.hpp"
#include "core/base/worker_pool.hpp"
#include "core/geometry/pose.hpp"
#include "core/terrain/registration.hpp"
#include "core/sensors/sensor_batch.hpp"
#include "core/terrain/voxel_map.hpp"

namespace terrascope {

struct TerrainConfig {
  GroundSegmentationConfig segmentation;
  GroundMeshConfig mesh;
  bool color = true;                            // project voxels and vertices into the images
  double color_range_m = 30.0;                  // color-mesh vertices farther from the camera are not painted
  std::int64_t max_image_age_ns = 600'000'000;  // a batch without images uses the latest ones this recent
  bool occlusion = true;        // test what hides a point from a camera (voxels, vertices, texels)
  bool texture_jobs = true;     // make texture jobs (take_texture_jobs()) for the texture stage
  float vertex_lift_m = 0.1F;   // visibility rays leave a ground vertex this far above it…
  float mesh_skip_m = 0.5F;     // …and ignore the ground mesh for this long (grazing rays over bumps)
  float voxel_skip_m = 0.2F;    // rays from a voxel ignore voxels this close (its own, adjacent ones)
  float camera_skip_m = 0.3F;   // the last metres before the camera (its housing, the robot) are ignored
  float image_margin = 0.05F;   // vertices this fraction of the image size outside it still count as seen
  // Texture jobs project texels from heights smoothed over this many cells around each vertex
  // (0: the vertex heights as they are). 2 (a 5 × 5 window) scored 0.1 dB above 1 on eval-texture.
  int texture_height_smoothing_cells = 2;
  // Keep every ground voxel in its MDB node (GroundNode::voxels, for exports from memory). With
  // a terrain store the store keeps them and memory holds only the mesh.
  bool keep_ground_voxels = true;
  OcclusionConfig occluders;
};

// The grid into every part of the terrain configuration that has a voxel or cell size.
inline void apply_grid(const GridConfig& grid, TerrainConfig& config) {
  config.segmentation.voxel_size_m = grid.voxel_size_m;
  config.mesh.cell_size_m = grid.cell_size_m();
}

struct TerrainBatchStats {
  std::size_t index = 0;
  std::size_t ground = 0;
  std::size_t nonground = 0;
  std::size_t colored = 0;  // voxels a camera saw
  std::size_t uncolored = 0;
  std::size_t images_used = 0;
  std::size_t images_skipped = 0;
  std::size_t nodes_created = 0;
  std::size_t vertices_painted = 0;  // color-mesh vertex colors improved
  std::size_t voxels_occluded = 0;   // voxels whose best view was hidden (they took the next best, or none)
  std::size_t vertex_views = 0;      // (vertex, camera) pairs in view of the cameras of the nodes in view…
  std::size_t vertex_views_occluded = 0;  // …of which something hid the vertex
  std::size_t texture_jobs = 0;
  std::size_t nodes_in_view = 0;
  std::size_t views_seeing_nothing = 0;  // new images that saw no ground vertex (a camera looking away)
  OcclusionStats occlusion;
  SegmentationStats segmentation;
  double segmentation_ms = 0.0;
  double color_ms = 0.0;  // voxel colors
  double pdb_ms = 0.0;
  double mdb_ms = 0.0;
  double color_mesh_ms = 0.0;
  double occlusion_ms = 0.0;   // updating the Embree scene
  double visibility_ms = 0.0;  // vertex visibility rays, color mesh, texture jobs
  std::size_t pdb_bytes = 0;   // the PDB and the MDB in memory after this batch
  std::size_t mdb_bytes = 0;
};

class TerrainBuilder {
 public:
  explicit TerrainBuilder(TerrainConfig config = {});

  // `trajectory` places the camera images (the registration stage's trajectory). The class
  // given to each of registration.voxels goes to `classes` when given.
  TerrainBatchStats add(const SensorBatch& batch, const BatchRegistration& registration, const Trajectory& trajectory,
                        Diagnostics* diagnostics = nullptr, std::vector<VoxelClass>* classes = nullptr);

  const VoxelMap& pdb() const { return pdb_; }
  const GroundMesh& mdb() const { return mdb_; }
  GroundMesh& mdb() { return mdb_; }
  const TerrainConfig& config() const { return config_; }
  // Voxels colored from each camera so far (index = camera index); a camera that colors
  // nothing has a calibration that projects nowhere.
  const std::vector<std::size_t>& colored_by_camera() const { return colored_by_camera_; }
  std::size_t camera_batches() const { return camera_batches_; }  // batches whose images were usable
  std::size_t raw_image_bytes() const { return raw_image_bytes_; }  // of the usable images so far
  // The last add()'s new voxels, ground and nonground, with their classes and colors.
  const std::vector<ColoredVoxel>& batch_voxels() const { return batch_voxels_; }

  // Paging (core/store/terrain_pager.hpp). evict() drops a node's ground and its PDB chunk from
  // memory; restore() brings a node's mesh back from its stored voxels (the mesh is the replay
  // of its ground voxels) and its nonground voxels when `nonground`; `set_colors`, when given,
  // puts the node's stored color-mesh colors back on the restored node.
  // drop_nonground() / load_nonground() page a PDB chunk alone (the voxels the occlusion test
  // needs are only those near the cameras).
  void evict(NodeKey key);
  void restore(std::span<const ColoredVoxel> voxels, bool nonground,
               const std::function<void(GroundNode&)>& set_colors = {});
  void drop_nonground(NodeKey key) { pdb_.remove(key); }
  void load_nonground(std::span<const ColoredVoxel> voxels);

  // The texture jobs of the batches added since the last call, in order.
  std::vector<TextureJob> take_texture_jobs() { return std::exchange(jobs_, {}); }

 private:
  // The nodes within range and (in plan) in front of a camera.
  std::vector<NodeKey> nodes_in_view(const BatchViews& views) const;
  void color_voxels(std::vector<ColoredVoxel>& voxels, const BatchViews& views, TerrainBatchStats& stats);
  // Vertex visibility of the nodes in view → the color mesh and texture jobs (new images).
  void paint_views(const BatchViews& views, std::span<const NodeKey> in_view, TerrainBatchStats& stats);

  // The steps of add().
  using GroundSlot = std::pair<GroundNode*, std::size_t>;  // a ground voxel's node and index in its voxels
  // The batch's views become the latest when some image is usable (returns whether).
  bool take_images(const SensorBatch& batch, const Trajectory& trajectory, Diagnostics* diagnostics,
                   TerrainBatchStats& stats);
  // The latest views when they are within max_image_age_ns of `stamp_ns`, else nothing.
  const BatchViews* recent_views(std::int64_t stamp_ns, TerrainBatchStats& stats) const;
  // Segments the registration's voxels (not empty) into `colored` (one per voxel, uncolored).
  void classify(const BatchRegistration& registration, std::vector<ColoredVoxel>& colored, TerrainBatchStats& stats,
                std::vector<VoxelClass>* classes);
  std::vector<GroundSlot> add_ground(std::span<const ColoredVoxel> voxels, TerrainBatchStats& stats);
  void update_occlusion(std::span<const NodeKey> in_view, std::span<const ColoredVoxel> voxels,
                        TerrainBatchStats& stats);
  // Colors the voxels from the views (when any), adds the nonground ones to the PDB and the
  // ground ones' colors to their MDB nodes.
  void color_and_add_voxels(std::vector<ColoredVoxel>& colored, const BatchViews* views,
                            std::span<const GroundSlot> ground_slots, TerrainBatchStats& stats);

  // The steps of paint_views(), per node in view.
  TextureJob job_grid(NodeKey key) const;  // the job's (smoothed) heights, no vertex seen yet
  // Sets job.visibility from the first `n_views` views; returns the views that see some vertex.
  std::uint32_t vertex_visibility(TextureJob& job, const BatchViews& views, std::size_t n_views,
                                  TerrainBatchStats& stats);
  // The color mesh: the node's measured vertices, from the best view that sees them.
  void paint_color_mesh(const TextureJob& job, const BatchViews& views, TerrainBatchStats& stats);

  TerrainConfig config_;
  GroundSegmenter segmenter_;
  VoxelMap pdb_;
  GroundMesh mdb_;
  std::optional<BatchViews> latest_views_;
  std::shared_ptr<const TextureImages> latest_images_;
  OcclusionScene occlusion_;
  WorkerPool pool_;
  std::vector<TextureJob> jobs_;
  std::vector<ColoredVoxel> batch_voxels_;
  std::size_t raw_image_bytes_ = 0;
  std::uint64_t next_images_id_ = 1;
  std::vector<std::size_t> colored_by_camera_;
  std::size_t camera_batches_ = 0;
};

}  // namespace terrascope
