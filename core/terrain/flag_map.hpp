#pragma once
// The voxel flag map of paper §3.2: one bit per voxel in a window of 2w × 2d × 2h voxels around
// the flag-map centre L_0. A point whose voxel bit is already set is redundant and dropped;
// otherwise the bit is set and the point becomes a new voxel (docs/architecture.md §3).
//
// Addressing is toroidal: the bit of key k lives at Eq. 2's index of k mod (2w, 2d, 2h), so
// moving the window only clears the slabs that leave it; nothing is copied.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Geometry>

#include "core/geometry/grid.hpp"
#include "core/sensors/sensor_batch.hpp"
#include "core/geometry/voxel_key.hpp"

namespace terrascope {

struct FlagMapConfig {
  double voxel_size_m = GridConfig{}.voxel_size_m;  // μ (apply_grid sets it)
  int half_extent_x = 768;     // w: the window spans ±w·μ east of L_0 (±76.8 m)
  int half_extent_y = 768;     // d: ±d·μ north (±76.8 m)
  int half_extent_z = 128;     // h: ±h·μ up (±12.8 m)
  // Shift policy: recentre L_0 on the sensor when it is this far from L_0.
  double shift_distance_xy_m = 12.8;
  double shift_distance_z_m = 3.2;

  void validate() const;  // throws ConfigError
};

struct FlagMapCounters {
  std::uint64_t points_seen = 0;
  std::uint64_t points_outside = 0;  // outside the window (or not finite)
  std::uint64_t new_voxels = 0;
  std::uint64_t redundant = 0;  // fell into a voxel whose bit was already set
  std::uint64_t shifts = 0;  // recentrings by the shift policy (maybe_shift)

  FlagMapCounters& operator+=(const FlagMapCounters& o);
};

class FlagMap {
 public:
  explicit FlagMap(const FlagMapConfig& config, const VoxelKey& center = {});
  ~FlagMap();
  FlagMap(const FlagMap&) = delete;
  FlagMap& operator=(const FlagMap&) = delete;

  const FlagMapConfig& config() const { return config_; }
  const FlagMapCounters& counters() const { return counters_; }

  // L_0 = center() · μ; always on the voxel grid.
  VoxelKey center() const { return center_; }
  Eigen::Vector3d center_m() const;

  // The voxel key of a world point, floor(p / μ).
  VoxelKey key_of(const Eigen::Vector3d& p_world_m) const;

  // Eq. 2: the index of p' = p_world − L_0 in the (non-toroidal) window, or nothing when
  // p' is outside −wμ ≤ x' < wμ, −dμ ≤ y' < dμ, −hμ ≤ z' < hμ. Height is innermost:
  // v = (2w·2h)·⌊y'/μ + d⌋ + 2h·⌊x'/μ + w⌋ + ⌊z'/μ + h⌋.
  std::optional<std::uint64_t> window_index(const Eigen::Vector3d& p_rel_m) const;

  bool in_window(const VoxelKey& k) const;
  bool test(const VoxelKey& k) const;  // false outside the window
  // Sets the bit of k. Returns true when it was clear (a new voxel); false when it was already
  // set or k is outside the window.
  bool test_and_set(const VoxelKey& k);

  // Eq. 1 + Eq. 2 for a run of points measured at one instant: transforms each point by
  // T_world_lidar, registers it, and appends the points that open a new voxel to `out`.
  // `first_point_index` is the index of points[0] in its batch (NewVoxel::point_index).
  void insert(std::span<const LidarPoint> points, const Eigen::Isometry3d& T_world_lidar,
              std::int64_t stamp_ns, std::vector<NewVoxel>& out, std::uint32_t first_point_index = 0);

  // Moves L_0 to `new_center`, clearing the bits of every voxel that leaves the window.
  void recenter(const VoxelKey& new_center);
  // Applies the shift policy for a sensor at `sensor_world_m`; returns true if it shifted.
  bool maybe_shift(const Eigen::Vector3d& sensor_world_m);

  void clear();  // all bits to zero, counters kept; free when nothing was set
  void reset_counters() { counters_ = {}; }
  std::uint64_t voxel_count_capacity() const { return bit_count_; }
  std::size_t memory_bytes() const { return word_count_ * sizeof(std::uint64_t); }
  std::uint64_t popcount() const;

 private:

  void clear_bits(std::uint64_t begin, std::uint64_t end);
  void clear_x_slab(std::int64_t key_begin, std::int64_t key_end);
  void clear_y_slab(std::int64_t key_begin, std::int64_t key_end);
  void clear_z_slab(std::int64_t key_begin, std::int64_t key_end);
  std::uint64_t toroidal_index(const VoxelKey& k) const;

  FlagMapConfig config_;
  VoxelKey center_;
  std::int64_t nx_, ny_, nz_;  // 2w, 2d, 2h
  std::uint64_t bit_count_;
  std::size_t word_count_;
  std::uint64_t* words_ = nullptr;
  FlagMapCounters counters_;
  bool dirty_ = false;  // a bit has been set since construction or the last clear()
};

}  // namespace terrascope
