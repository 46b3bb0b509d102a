#pragma once
// Runs the registration stage over a whole source, in time order (the headless pipeline).

#include <functional>
#include <vector>

#include "core/export/tum_trajectory.hpp"
#include "core/sensors/batch_source.hpp"
#include "core/terrain/registration.hpp"
#include "core/pipeline/run_summary.hpp"

namespace terrascope {

struct RegistrationRunOptions {
  RegistrationConfig registration;
  std::size_t max_batches = 0;  // 0: all
  bool keep_voxels = false;     // collect every new voxel (for the PLY export)
  bool keep_trajectory = false;  // collect every batch's pose (for --trajectory)
};

struct RegistrationRunResult {
  RunSummary summary;
  std::vector<NewVoxel> voxels;  // when keep_voxels
  std::vector<TrajectoryEntry> trajectory;  // when keep_trajectory
  std::optional<Geodetic> anchor;           // the map's, once a batch had navigation
};

using BatchCallback = std::function<void(const BatchLine&)>;

RegistrationRunResult run_registration(BatchSource& source, const RegistrationRunOptions& options,
                                       const BatchCallback& on_batch = {});

}  // namespace terrascope
