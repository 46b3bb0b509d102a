#pragma once
// The terrain stage of the pipeline: a batch's new voxels → ground segmentation → colors from
// the camera images → PDB (nonground voxels) and MDB (ground nodes), and the color mesh (the
// paper's baseline: one color per MDB vertex, refreshed whenever a camera sees it better).

#include <cstdint>
#include <optional>
#include <vector>

#include "core/error.hpp"
#include "core/ground_mesh.hpp"
#include "core/ground_segmentation.hpp"
#include "core/image_colorizer.hpp"
#include "core/pose.hpp"
#include "core/registration.hpp"
#include "core/sensor_batch.hpp"
#include "core/voxel_map.hpp"

namespace terrascope {

struct TerrainConfig {
  GroundSegmentationConfig segmentation;
  GroundMeshConfig mesh;
  bool color = true;                            // project voxels and vertices into the images
  double color_range_m = 30.0;                  // color-mesh vertices farther from the camera are not painted
  std::int64_t max_image_age_ns = 600'000'000;  // a batch without images uses the latest ones this recent
};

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
  SegmentationStats segmentation;
  double segmentation_ms = 0.0;
  double color_ms = 0.0;  // voxel colors
  double pdb_ms = 0.0;
  double mdb_ms = 0.0;
  double color_mesh_ms = 0.0;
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

 private:
  std::size_t paint_color_mesh(const BatchViews& views);

  TerrainConfig config_;
  GroundSegmenter segmenter_;
  VoxelMap pdb_;
  GroundMesh mdb_;
  std::optional<BatchViews> latest_views_;
  std::vector<std::size_t> colored_by_camera_;
  std::size_t camera_batches_ = 0;
};

}  // namespace terrascope
