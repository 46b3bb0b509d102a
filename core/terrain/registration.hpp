#pragma once
// The registration stage: navigation → sanity check → poses (Eq. 1), LiDAR points → flag map
// (Eq. 2) → new voxels. One call per SensorBatch, in time order.

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "core/terrain/flag_map.hpp"
#include "core/geometry/geodesy.hpp"
#include "core/geometry/pose.hpp"
#include "core/geometry/pose_sanity.hpp"
#include "core/sensors/sensor_batch.hpp"
#include "core/geometry/voxel_key.hpp"

namespace terrascope {

struct RegistrationConfig {
  FlagMapConfig flag_map;
  TrajectoryConfig trajectory;
  PoseSanityConfig sanity;         // glitched navigation samples never become poses
  std::optional<Geodetic> anchor;  // the world origin; the first navigation fix when unset
};

// Why a batch registered nothing. Its firings take poses interpolated between the accepted
// navigation samples around them; when a rejected sample lies between those, the poses span
// a glitch of unknown extent and the points would be smeared into the map. At the edges of a
// glitch, within one sample period: a batch whose last firings come before the glitch's
// first sample is registered (those poses extrapolate from good samples), and one whose first
// firings come before the first good sample after a glitch is rejected.
// The grid's voxel size into the flag map (the only size registration has).
inline void apply_grid(const GridConfig& grid, RegistrationConfig& config) {
  config.flag_map.voxel_size_m = grid.voxel_size_m;
}

enum class BatchRejection : std::uint8_t {
  kNone,
  kNavRejectedInWindow,  // a sample between the first and last firing was rejected
  kNavRejectedAcross,    // the poses interpolate across rejected samples just outside
};

std::string_view to_string(BatchRejection r);

// What registering one batch did, without its voxels: what a batch's report keeps.
struct RegistrationStats {
  std::size_t index = 0;
  std::int64_t stamp_ns = 0;
  std::size_t points_sensed = 0;
  std::size_t points_without_pose = 0;  // firings the trajectory could not place
  bool rejected = false;                // nothing registered: see BatchRejection
  BatchRejection rejection = BatchRejection::kNone;
  std::size_t points_rejected = 0;                 // the points of a rejected batch
  FlagMapCounters counters;                        // this batch's share of the flag map counters
  std::optional<Eigen::Isometry3d> T_world_lidar;  // at the batch time; empty when rejected
  double elapsed_ms = 0.0;                         // transform + flag map, wall clock
};

struct BatchRegistration : RegistrationStats {
  std::vector<NewVoxel> voxels;  // the voxels this batch opened
};

class Registration {
 public:
  explicit Registration(const RegistrationConfig& config = {});

  BatchRegistration process(const SensorBatch& batch);

  // Called whenever the flag-map window has moved (placed, for the first pose, or recentred),
  // before the batch's points are inserted, with the centre it had before (none the first
  // time). The terrain store pages nodes in and sets the bits of the voxels it already holds,
  // so a revisited place adds no duplicate voxels.
  using WindowMovedHook = std::function<void(FlagMap&, const std::optional<VoxelKey>& previous_center)>;
  void set_window_moved_hook(WindowMovedHook hook) { window_moved_ = std::move(hook); }

  const FlagMap& flag_map() const { return flag_map_; }
  const Trajectory& trajectory() const { return trajectory_; }
  // The world frame; empty until the anchor is known.
  const std::optional<LocalTangentPlane>& world() const { return world_; }
  // Samples the trajectory refused (not finite).
  std::size_t nav_rejected() const { return nav_rejected_; }
  // The sanity check's counts (zero when it is disabled), and the batches it stopped.
  std::size_t nav_samples_rejected() const { return sanity_.rejected(); }
  std::size_t nav_resyncs() const { return sanity_.resyncs(); }
  std::size_t batches_rejected() const { return batches_rejected_; }

 private:
  struct NavVerdictAt {
    std::int64_t stamp_ns;
    bool accepted;
  };
  void ingest_nav(const std::vector<NavSample>& nav);
  BatchRejection judge_window(std::int64_t first_ns, std::int64_t last_ns, std::int64_t horizon_ns) const;

  RegistrationConfig config_;
  FlagMap flag_map_;
  Trajectory trajectory_;
  std::optional<LocalTangentPlane> world_;
  PoseSanity sanity_;
  std::deque<NavVerdictAt> nav_verdicts_;  // recent samples judged by the sanity check
  std::optional<std::int64_t> last_nav_stamp_ns_;
  std::size_t nav_rejected_ = 0;
  std::size_t batches_rejected_ = 0;
  bool centred_ = false;
  WindowMovedHook window_moved_;
};

}  // namespace terrascope
