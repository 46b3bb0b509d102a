#pragma once
// Which navigation places the sweeps (`--navigation`, docs/odometry.md): the source's INS as it
// stands, LiDAR odometry alone, or LiDAR odometry fused with the source's GNSS/IMU/odometry;
// `auto` picks from what the source's navigation measures.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "core/geometry/nav_sample.hpp"

namespace terrascope::odometry {

enum class NavigationMode : std::uint8_t { kAuto, kIns, kLidar, kFused };

std::string_view to_string(NavigationMode m);

// What a source's navigation measures, from a stretch of its samples.
struct NavigationSurvey {
  std::size_t samples = 0;
  double full_pose_rate_hz = 0.0;  // samples with position, altitude and attitude
  std::size_t position_samples = 0;  // samples with at least a horizontal position
};
NavigationSurvey survey_navigation(std::span<const NavSample> samples);

// The INS places sweeps when its whole pose comes at this rate or faster.
inline constexpr double kInsMinRateHz = 10.0;

// The mode `requested` resolves to for a source with `survey`: auto → ins when the full pose
// comes at ≥ kInsMinRateHz, else fused when there are positions, else lidar. `missing` says
// what an explicit ins or fused lacks ("" when it has what it needs; the caller exits 2).
NavigationMode resolve_navigation(NavigationMode requested, const NavigationSurvey& survey, std::string& missing);

}  // namespace terrascope::odometry
