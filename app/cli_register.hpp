#pragma once
// `terrascope-cli register`: the headless registration run (Eq. 1 + Eq. 2) over a KITTI raw
// drive or the simulated robot.

#include <string>

#include "core/odometry/navigation_mode.hpp"

namespace CLI {
class App;
}

namespace terrascope::cli {

struct RegisterArgs {
  std::string input;       // KITTI drive directory
  double sim_seconds = 0.0;  // > 0: the simulated robot instead, for this long
  std::string json_path;
  std::string ply_path;
  double voxel_size_m = 0.0;  // 0: the FlagMapConfig default
  bool quiet = false;         // no per-batch lines
  odometry::NavigationMode navigation = odometry::NavigationMode::kAuto;
  std::string trajectory_path;
};

void add_register_command(CLI::App& app, RegisterArgs& args);
int run_register(const RegisterArgs& args);

}  // namespace terrascope::cli
