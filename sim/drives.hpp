#pragma once
// The fixed simulator drives that accuracy is measured on (README, eval-ground, tests):
// "default" is the default world (rolling hills up to ~14°), "hilly" the same layout with
// twice the terrain amplitude (slopes up to ~28°). The seed picks the world and the GPS/IMU
// noise; seed 1 is the one parameters were tuned on.

#include <cstdint>
#include <optional>
#include <string_view>

#include "sim/sim_source.hpp"

namespace terrascope::sim {

inline std::optional<SimConfig> standard_drive(std::string_view name, std::uint64_t seed, double seconds) {
  SimConfig config;
  config.world.seed = seed;
  config.nav.seed = seed;
  config.duration_s = seconds;
  if (name == "hilly") {
    config.world.terrain_amplitude = 2.0;
  } else if (name != "default") {
    return std::nullopt;
  }
  return config;
}

}  // namespace terrascope::sim
