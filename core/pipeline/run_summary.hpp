#pragma once
// What a registration run reports: totals, per-batch figures and their medians.

#include <cstdint>
#include <string>
#include <vector>

#include "core/terrain/registration.hpp"

namespace terrascope {

struct BatchLine {
  std::size_t index = 0;
  double time_s = 0.0;  // since the first batch
  std::size_t points_sensed = 0;
  std::size_t new_voxels = 0;
  double redundant_fraction = 0.0;
  double registration_ms = 0.0;
};

struct RunSummary {
  std::string source;
  std::size_t frames = 0;
  std::uint64_t points_sensed = 0;
  std::uint64_t voxels_registered = 0;
  std::uint64_t redundant_points = 0;
  std::uint64_t points_outside_window = 0;
  std::uint64_t points_without_pose = 0;
  std::uint64_t window_shifts = 0;
  std::size_t batches_rejected = 0;  // by the pose sanity check: nothing registered
  std::uint64_t points_rejected = 0;
  std::size_t warnings = 0;
  std::vector<BatchLine> batches;

  // Redundant points over the points that fell inside the flag-map window (the paper's
  // "removed redundant points").
  double redundant_fraction() const;
  double registration_ms_median() const;
  double duration_s() const { return batches.empty() ? 0.0 : batches.back().time_s; }

  void add(const BatchRegistration& r, std::int64_t first_stamp_ns);
  std::string to_json() const;
  std::string to_text() const;
};

std::string format_batch_line(const BatchLine& b);

}  // namespace terrascope
