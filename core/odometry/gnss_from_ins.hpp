#pragma once
// `--gnss-from-ins HZ [--gnss-sigma M]`: an INS's navigation turned into what a GNSS receiver
// alone would give — a fix (latitude, longitude, height) at HZ with Gaussian noise of σ M
// metres per axis, no attitude, no velocity — to try the fusion on a log that has an INS
// (KITTI's OXTS) and score it against that INS. Which samples become fixes, and each one's noise,
// are pure functions of its time stamp and the seed, so the batches' overlapping samples agree.

#include <cstdint>
#include <vector>

#include "core/geometry/nav_sample.hpp"

namespace terrascope::odometry {

struct GnssFromIns {
  double rate_hz = 0.0;  // 0: off
  double sigma_m = 0.0;
  std::uint64_t seed = 1;
};

// Keeps, of samples spaced `ins_period_ns` apart, the first in each 1/rate_hz of time, as fixes.
void degrade_to_gnss(std::vector<NavSample>& samples, const GnssFromIns& options, std::int64_t ins_period_ns);

// The spacing of time-ordered samples (their median gap); 0 with fewer than two.
std::int64_t median_spacing_ns(const std::vector<NavSample>& samples);

}  // namespace terrascope::odometry
