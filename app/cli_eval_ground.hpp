#pragma once
// `terrascope-cli eval-ground`: ground segmentation scored against the simulator's labels on
// fixed drives (the default world, a hilly one, and any seed), for the paper's method and the
// local variant.

#include <cstdint>
#include <string>

#include "core/geometry/pose.hpp"

namespace CLI {
class App;
}

namespace terrascope::cli {

struct EvalGroundArgs {
  double seconds = 60.0;
  std::string drive = "all";  // default | hilly | all
  std::uint64_t seed = 1;     // world and navigation seed
  AttitudeSmoothing attitude_smoothing = TrajectoryConfig{}.attitude_smoothing;
  std::string json_path;
  bool verbose = false;
};

void add_eval_ground_command(CLI::App& app, EvalGroundArgs& args);
int run_eval_ground(const EvalGroundArgs& args);

}  // namespace terrascope::cli
