#pragma once
// `terrascope-cli eval-texture`: the ground colors of the texture mesh and of the color mesh
// scored against the simulator's true ground color (PSNR over the observed texels) on a fixed
// drive, with the TDB's memory against the images that painted it and the real-time factor of
// the whole pipeline with texturing on.

#include <cstdint>
#include <string>

#include "core/geometry/pose.hpp"
#include "gpu/texture_backend.hpp"

namespace CLI {
class App;
}

namespace terrascope::cli {

struct EvalTextureArgs {
  double seconds = 60.0;
  std::string drive = "default";  // default | hilly
  std::uint64_t seed = 1;
  gpu::TextureBackend texture = gpu::TextureBackend::kAuto;  // not kOff
  int stride = 2;                // score every stride-th texel along x and y
  AttitudeSmoothing attitude_smoothing = TrajectoryConfig{}.attitude_smoothing;
  double nav_noise = 1.0;        // scales the simulated GPS/IMU noise (0: perfect poses)
  std::string crop_path;         // a side-by-side PNG: texture | color mesh | truth
  std::string json_path;
};

void add_eval_texture_command(CLI::App& app, EvalTextureArgs& args);
int run_eval_texture(const EvalTextureArgs& args);

}  // namespace terrascope::cli
