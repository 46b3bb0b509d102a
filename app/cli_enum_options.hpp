#pragma once
// The options whose values name an enum, shared by the commands that take them: each name maps
// to its value (any case), others are refused with the list of names. The defaults stay those of
// the configuration structs the values go into.

#include <map>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/geometry/pose.hpp"
#include "core/odometry/navigation_mode.hpp"
#include "core/store/map_store.hpp"
#include "core/store/store_codec.hpp"
#include "core/terrain/ground_segmentation.hpp"
#include "gpu/texture_backend.hpp"

namespace terrascope::cli {

// An option whose value is one of `names` (any case), stored as the enum value it names; others
// are refused with the list of names.
template <typename Enum>
void add_enum_option(CLI::App& cmd, const std::string& flag, Enum& value, const std::map<std::string, Enum>& names,
                     const std::string& help) {
  std::vector<std::string> keys;
  for (const auto& entry : names) keys.push_back(entry.first);
  cmd.add_option_function<std::string>(
         flag,
         [&value, names](const std::string& name) {
           for (const auto& [key, v] : names) {
             if (CLI::detail::to_lower(name) == key) value = v;
           }
         },
         help)
      ->check(CLI::IsMember(keys, CLI::ignore_case));
}

inline void add_attitude_smoothing_option(CLI::App& cmd, AttitudeSmoothing& value) {
  add_enum_option(
      cmd, "--attitude-smoothing", value,
      {{"off", AttitudeSmoothing::kOff}, {"tilt", AttitudeSmoothing::kTilt}, {"full", AttitudeSmoothing::kFull}},
      "Smooth the navigation's attitude: off, tilt (roll and pitch, the default) or full (heading too)");
}

inline void add_navigation_option(CLI::App& cmd, odometry::NavigationMode& value) {
  add_enum_option(cmd, "--navigation", value,
                  {{"auto", odometry::NavigationMode::kAuto},
                   {"ins", odometry::NavigationMode::kIns},
                   {"lidar", odometry::NavigationMode::kLidar},
                   {"fused", odometry::NavigationMode::kFused}},
                  "What places the sweeps: ins (the source's INS as it stands), lidar (LiDAR odometry, anchored on "
                  "the source's navigation at the first sweep, none used after it), fused (LiDAR odometry with every "
                  "GNSS fix and attitude the source has) or auto (the default: ins when the source has an INS pose at "
                  ">= 10 Hz, else fused when it has fixes, else lidar)");
}

inline void add_ground_method_option(CLI::App& cmd, GroundMethod& value) {
  add_enum_option(cmd, "--method", value,
                  {{"local", GroundMethod::kLocalHistogram}, {"paper", GroundMethod::kGlobalHistogram}},
                  "Ground segmentation: local (default) or paper (global histogram)");
}

inline void add_texture_codec_option(CLI::App& cmd, TextureCodec& value) {
  add_enum_option(cmd, "--texture-codec", value, {{"zstd", TextureCodec::kZstd}, {"png", TextureCodec::kPng}},
                  "Node textures in the map: zstd (default) or png");
}

inline void add_durability_option(CLI::App& cmd, Durability& value) {
  add_enum_option(cmd, "--durability", value, {{"normal", Durability::kNormal}, {"full", Durability::kFull}},
                  "Map commits: normal (the default: a batch reported durable survives a crash of the program, "
                  "not always a power loss) or full (every commit synced: it survives a power loss too)");
}

// `--texture`: all four painters (cpu, gl, auto, off), or without `off` where a painter is needed.
inline void add_texture_option(CLI::App& cmd, gpu::TextureBackend& value, const std::string& help,
                               bool with_off = true) {
  std::map<std::string, gpu::TextureBackend> names = gpu::texture_backend_names();
  if (!with_off) names.erase("off");
  add_enum_option(cmd, "--texture", value, names, help);
}

}  // namespace terrascope::cli
