#pragma once
// `terrascope-cli eval-odometry`: a simulator drive placed by `--navigation` (LiDAR odometry alone,
// fused with the simulated GNSS, or the INS) and scored against the simulator's exact truth: the
// KITTI odometry metric over 100–400 m segments, the worst and RMS horizontal position error (and
// in each half of the drive), the speed error, and how many sweeps were flagged degenerate.

#include <cstdint>
#include <string>

#include "core/odometry/navigation_mode.hpp"
#include "sim/nav_sim.hpp"

namespace CLI {
class App;
}

namespace terrascope::cli {

struct EvalOdometryArgs {
  double seconds = 60.0;
  std::string drive = "default";
  std::uint64_t seed = 1;
  double speed_mps = 0.0;  // 0: the drive's own
  sim::NavKind nav = sim::NavKind::kNone;
  double gnss_rate_hz = 1.0;
  double gnss_sigma_m = 2.0;
  double glitches_per_min = 0.0;  // GPS jumps of 6 m lasting 1–3 s
  odometry::NavigationMode navigation = odometry::NavigationMode::kAuto;
  std::string json_path;
};

void add_eval_odometry_command(CLI::App& app, EvalOdometryArgs& args);
int run_eval_odometry(const EvalOdometryArgs& args);

}  // namespace terrascope::cli
