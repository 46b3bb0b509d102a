#pragma once
// The odometry's local map: the points of the last sweeps around the robot, at most
// `max_points_per_voxel` in each voxel of a sparse grid, with the nearest-neighbour query ICP
// asks for every point of every iteration. Voxels farther than a radius from the robot are
// dropped, so it holds a bounded neighbourhood however long the drive (docs/odometry.md).
//
// The voxels live in one flat array found through an open-addressing hash table (linear
// probing, power-of-two size): a query looks into its own voxel and only those neighbours whose
// box lies nearer than the best point found so far, so it costs a few probes, not 27.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace terrascope::odometry {

struct LocalMapConfig {
  double voxel_size_m = 1.0;
  int max_points_per_voxel = 20;
  // Voxels whose centre is farther than this from the robot are dropped.
  double radius_m = 100.0;
};

// A voxel's points as a plane: its centroid, unit normal (the covariance's weakest axis), how
// planar it is ((λ_mid − λ_min) / λ_max: 1 for points spread evenly over a plane, 0 for an
// isotropic blob or a line) and how thin (1 − λ_min / λ_mid: 1 for a plane or a line, 0 for a
// blob). ICP takes a voxel as a plane by its thinness, the degeneracy check by its planarity
// (lidar_odometry.hpp says why each).
struct LocalPlane {
  Eigen::Vector3d centroid;
  Eigen::Vector3d normal;
  double planarity = 0.0;
  double thinness = 0.0;
};

// The voxel p lies in on a grid of 1/inverse_voxel metres; nothing when p is not finite or lies
// beyond ±2^20 voxels. And that index packed into 63 bits (21 a coordinate), for hash tables.
std::optional<Eigen::Vector3i> voxel_index(const Eigen::Vector3d& p, double inverse_voxel);
std::uint64_t pack_voxel(const Eigen::Vector3i& i);

class LocalMap {
 public:
  explicit LocalMap(const LocalMapConfig& config = {});

  // Adds points (in the map frame) to their voxels while a voxel has room; non-finite points
  // and points beyond the grid's reach (±2^20 voxels) are skipped.
  void add(std::span<const Eigen::Vector3d> points);
  // Drops the voxels farther than the radius from `center`.
  void remove_far_from(const Eigen::Vector3d& center);
  void clear();

  struct Neighbour {
    Eigen::Vector3d point;
    double distance_sq = 0.0;
    // The plane of the neighbour's voxel, fitted when its points last changed (planarity 0:
    // fewer than 5 points, no plane).
    Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
    float thinness = 0.0F;
    float planarity = 0.0F;
  };
  // The map point nearest `q` within `max_distance_m` (searched in q's voxel and the 26 around
  // it, so at most one voxel away); nothing when none is that near.
  std::optional<Neighbour> nearest(const Eigen::Vector3d& q, double max_distance_m) const;
  // The plane of the points in q's voxel; nothing when it holds fewer than 5.
  std::optional<LocalPlane> plane_at(const Eigen::Vector3d& q) const;

  bool empty() const { return voxels_.empty(); }
  std::size_t voxel_count() const { return voxels_.size(); }
  std::size_t point_count() const;
  std::vector<Eigen::Vector3d> points() const;
  const LocalMapConfig& config() const { return config_; }

 private:
  struct Voxel {
    std::uint64_t key = 0;
    Eigen::Vector3i index = Eigen::Vector3i::Zero();
    std::uint32_t count = 0;
    std::uint32_t fitted = 0;  // the count its plane was fitted at
    Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
    float thinness = 0.0F;
    float planarity = 0.0F;
  };
  static constexpr std::uint32_t kEmpty = 0xffffffffU;

  std::optional<Eigen::Vector3i> index_of(const Eigen::Vector3d& p) const;
  std::uint32_t find(std::uint64_t key) const;  // the voxel's slot in voxels_, or kEmpty
  void insert_slot(std::uint64_t key, std::uint32_t voxel);
  void rebuild_table(std::size_t capacity);
  std::optional<LocalPlane> fit(std::uint32_t voxel) const;
  const Eigen::Vector3f* points_of(std::uint32_t voxel) const {
    return pool_.data() + static_cast<std::size_t>(voxel) * max_points_;
  }

  LocalMapConfig config_;
  double inverse_voxel_ = 1.0;
  std::size_t max_points_ = 20;
  std::vector<Voxel> voxels_;
  std::vector<Eigen::Vector3f> pool_;  // max_points_ per voxel, in voxels_'s order
  std::vector<std::uint32_t> table_;   // open addressing: slot → index into voxels_
  std::uint64_t mask_ = 0;
};

}  // namespace terrascope::odometry
