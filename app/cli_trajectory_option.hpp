#pragma once
// `--attitude-smoothing off|tilt|full`, shared by the commands that run the pipeline.

#include <CLI/CLI.hpp>
#include <optional>
#include <string>

#include "core/pose.hpp"

namespace terrascope::cli {

inline std::optional<AttitudeSmoothing> parse_attitude_smoothing(const std::string& name) {
  if (name == "off") return AttitudeSmoothing::off;
  if (name == "tilt") return AttitudeSmoothing::tilt;
  if (name == "full") return AttitudeSmoothing::full;
  return std::nullopt;
}

inline void add_attitude_smoothing_option(CLI::App& cmd, std::string& value) {
  cmd.add_option("--attitude-smoothing", value,
                 "Smooth the navigation's attitude: off, tilt (roll and pitch, the default) or full (heading too)")
      ->check(CLI::IsMember({"off", "tilt", "full"}));
}

}  // namespace terrascope::cli
