#pragma once
// The sweeps' poses as a trajectory file (`--trajectory`): the TUM RGB-D benchmark's text
// format, one line `t x y z qx qy qz qw` per mapped sweep in sweep order — t the sweep's
// reference time (the time it was deskewed to) in Unix seconds, the LiDAR's position in the
// map's ENU frame in metres and its orientation as a unit quaternion with qw ≥ 0 — after `#`
// lines giving the map's anchor and listing the sweeps that were not mapped (evo, the TUM tools
// and most SLAM evaluation scripts read it as it stands; they skip `#` lines).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "core/geometry/geodesy.hpp"
#include "core/sensors/sensor_batch.hpp"
#include "core/terrain/registration.hpp"

namespace terrascope {

struct TrajectoryEntry {
  std::size_t index = 0;     // the batch's index in the source
  std::int64_t stamp_ns = 0;
  std::optional<Eigen::Isometry3d> T_world_lidar;  // empty: the sweep was not mapped
  std::string why_not;       // for one not mapped: why (a rejection, no pose)
  std::string placed_by;     // "ins", "lidar", "fused": what placed it
};

// A batch's entry: its pose as registration placed it (none when it rejected the batch, with
// the rejection as the reason) and what placed it.
TrajectoryEntry trajectory_entry(const RegistrationStats& registration, PlacedBy placed_by);

// Writes the file; IoError naming it when it cannot be written whole. `anchor` empty: no sweep
// was placed (the file then holds only its `#` lines).
void write_tum_trajectory(const std::filesystem::path& path, const std::optional<Geodetic>& anchor,
                          const std::vector<TrajectoryEntry>& entries);

}  // namespace terrascope
