#pragma once
// Runs the registration stage over a whole source, in time order (the headless pipeline).

#include <functional>
#include <vector>

#include "core/sensors/batch_source.hpp"
#include "core/terrain/registration.hpp"
#include "core/pipeline/run_summary.hpp"

namespace terrascope {

struct RegistrationRunOptions {
  RegistrationConfig registration;
  std::size_t max_batches = 0;  // 0: all
  bool keep_voxels = false;     // collect every new voxel (for the PLY export)
};

struct RegistrationRunResult {
  RunSummary summary;
  std::vector<NewVoxel> voxels;  // when keep_voxels
};

using BatchCallback = std::function<void(const BatchLine&)>;

RegistrationRunResult run_registration(BatchSource& source, const RegistrationRunOptions& options,
                                       const BatchCallback& on_batch = {});

}  // namespace terrascope
