#include "core/pipeline/registration_run.hpp"

namespace terrascope {

RegistrationRunResult run_registration(BatchSource& source, const RegistrationRunOptions& options,
                                       const BatchCallback& on_batch) {
  RegistrationRunResult result;
  result.summary.source = source.name();
  Registration registration(options.registration);
  const std::size_t n = options.max_batches == 0 ? source.size() : std::min(source.size(), options.max_batches);
  const std::int64_t first_stamp = n > 0 ? source.stamp_ns(0) : 0;
  for (std::size_t i = 0; i < n; ++i) {
    const SensorBatch batch = source.read(i);
    BatchRegistration r = registration.process(batch);
    result.summary.add(r, first_stamp);
    if (on_batch) on_batch(result.summary.batches.back());
    if (options.keep_voxels) result.voxels.insert(result.voxels.end(), r.voxels.begin(), r.voxels.end());
    if (options.keep_trajectory) result.trajectory.push_back(trajectory_entry(r, batch.placement.by));
  }
  if (registration.world()) result.anchor = registration.world()->anchor();
  result.summary.warnings = source.diagnostics().total() + registration.nav_rejected();
  return result;
}

}  // namespace terrascope
