#pragma once
// Ground segmentation of the voxels a batch registers (paper §3.3, docs/architecture.md §1):
//
// - kGlobalHistogram, the paper's method: one histogram of voxel heights per batch; the
//   ground is the dominant peak below the sensor, its height range the run of bins around the
//   peak that stay above a fraction of it; voxels inside the range (plus a margin) are ground.
// - kLocalHistogram, for slopes, kerbs and overhangs: the same histogram per ground patch
//   (1.6 m square by default), the patch's lowest supported height seeds a plane fit to the
//   voxels just above it; patches continue the ground already in the MDB, and a patch whose
//   surface rises implausibly above its neighbours' (a car roof, a canopy seen without the
//   ground under it) takes its neighbours' surface instead.

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/grid.hpp"
#include "core/terrain/ground_mesh.hpp"
#include "core/geometry/voxel_key.hpp"
#include "core/terrain/voxel_map.hpp"

namespace terrascope {

enum class GroundMethod : std::uint8_t { kGlobalHistogram, kLocalHistogram };

struct GroundSegmentationConfig {
  GroundMethod method = GroundMethod::kLocalHistogram;
  double voxel_size_m = GridConfig{}.voxel_size_m;  // histogram bin = one voxel layer

  // kGlobalHistogram
  double peak_fraction = 0.1;           // the ground range is where the histogram stays ≥ this × the peak
  double global_margin_m = 0.1;         // added above and below the range
  double min_sensor_clearance_m = 0.5;  // the peak is searched this far below the sensor and lower

  // kLocalHistogram
  int patch_cells = 16;     // patch side in cells; divides the node side (128)
  int min_support = 3;      // voxels in the lowest two layers that make a patch's seed
  double fit_band_m = 0.4;  // voxels up to this above the seed fit the patch plane
  int refit_passes = 2;     // refits to the voxels within [−below, +above] of the plane
  double refit_below_m = 0.2;
  double refit_above_m = 0.2;
  double above_surface_m = 0.25;  // a voxel up to this above its patch's surface is ground
  double max_slope_deg = 35.0;    // steeper fitted planes are not trusted
  double max_step_m = 0.7;        // a patch this far above a neighbour where they meet is not ground
  int min_mdb_cells = 8;          // MDB cells in a patch that make it continue the MDB's ground
};

struct SegmentationStats {
  std::size_t ground = 0;
  std::size_t nonground = 0;
  std::size_t patches = 0;           // kLocalHistogram: patches with new voxels
  std::size_t patches_from_mdb = 0;  // … whose surface continues the MDB
  std::size_t patches_replaced = 0;  // … whose own surface failed the continuity test
};

class GroundSegmenter {
 public:
  explicit GroundSegmenter(GroundSegmentationConfig config = {});

  // The class of each voxel, in order. `sensor_world_m` is the LiDAR's position at the batch
  // time; `mdb` (may be null) is the ground mesh so far.
  std::vector<VoxelClass> classify(std::span<const NewVoxel> voxels, const Eigen::Vector3d& sensor_world_m,
                                   const GroundMesh* mdb, SegmentationStats* stats = nullptr);

  const GroundSegmentationConfig& config() const { return config_; }

  struct Plane {  // z = a + b·dx + c·dy around a patch centre
    double a = 0.0, b = 0.0, c = 0.0;
    double at(double dx, double dy) const { return a + b * dx + c * dy; }
  };

 private:
  class LocalPass;  // classify_local()'s steps over one batch's patches (ground_segmentation.cpp)

  void classify_global(std::span<const NewVoxel> voxels, const Eigen::Vector3d& sensor_world_m,
                       std::vector<VoxelClass>& out) const;
  void classify_local(std::span<const NewVoxel> voxels, const Eigen::Vector3d& sensor_world_m, const GroundMesh* mdb,
                      std::vector<VoxelClass>& out, SegmentationStats& stats);

  GroundSegmentationConfig config_;
  // Scratch reused across batches (no allocation per batch once warm).
  struct PackedVoxel {
    float x_m, y_m, z_m;
    std::int32_t key_z;
  };
  std::vector<std::uint32_t> order_;  // voxel indices in patch order
  std::vector<PackedVoxel> sorted_;   // the voxels in that order
  std::vector<std::uint32_t> patch_begin_;
};

}  // namespace terrascope
