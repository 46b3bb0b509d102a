#include "core/odometry/navigation_mode.hpp"

#include <algorithm>
#include <cstdio>

namespace terrascope::odometry {
namespace {

// Samples per second over the span of those that pass `keep` (0 with fewer than two).
template <class Keep>
double rate_hz(std::span<const NavSample> samples, Keep keep) {
  std::size_t n = 0;
  std::int64_t first = 0, last = 0;
  for (const NavSample& s : samples) {
    if (!keep(s)) continue;
    if (n == 0) first = s.stamp_ns;
    last = s.stamp_ns;
    ++n;
  }
  if (n < 2 || last <= first) return 0.0;
  return static_cast<double>(n - 1) / (static_cast<double>(last - first) * 1e-9);
}

}  // namespace

std::string_view to_string(NavigationMode m) {
  switch (m) {
    case NavigationMode::kAuto: return "auto";
    case NavigationMode::kIns: return "ins";
    case NavigationMode::kLidar: return "lidar";
    case NavigationMode::kFused: return "fused";
  }
  return "?";
}

NavigationSurvey survey_navigation(std::span<const NavSample> samples) {
  NavigationSurvey s;
  s.samples = samples.size();
  s.full_pose_rate_hz = rate_hz(samples, [](const NavSample& n) { return has_full_pose(n); });
  s.position_samples = static_cast<std::size_t>(std::count_if(
      samples.begin(), samples.end(), [](const NavSample& n) { return (n.content & nav_content::kHorizontal) != 0; }));
  return s;
}

NavigationMode resolve_navigation(NavigationMode requested, const NavigationSurvey& survey, std::string& missing) {
  missing.clear();
  const bool ins = survey.full_pose_rate_hz >= kInsMinRateHz;
  const bool positions = survey.position_samples > 0;
  switch (requested) {
    case NavigationMode::kAuto:
      if (ins) return NavigationMode::kIns;
      if (positions) return NavigationMode::kFused;
      return NavigationMode::kLidar;
    case NavigationMode::kIns:
      if (!ins) {
        char rate[64];
        std::snprintf(rate, sizeof rate, "%.1f Hz", survey.full_pose_rate_hz);
        missing = survey.samples == 0 ? "the source has no navigation (an INS's position and attitude at >= 10 Hz)"
                                      : std::string("the source's navigation has no INS pose at >= 10 Hz (full poses at ") +
                                            rate + ")";
      }
      return NavigationMode::kIns;
    case NavigationMode::kFused:
      if (!positions) missing = "the source has no GNSS positions to fuse (no navigation samples with a position)";
      return NavigationMode::kFused;
    case NavigationMode::kLidar:
      return NavigationMode::kLidar;
  }
  return requested;
}

}  // namespace terrascope::odometry
