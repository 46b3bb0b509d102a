#pragma once
// `terrascope-cli build`: the terrain pipeline over a log — registration, ground segmentation,
// PDB, MDB, TDB — with per-batch stage timings, the exports (voxels.ply, ground.glb with the
// node textures, ground.obj + .mtl + textures/, ground-colormesh.glb), a summary.json and
// optionally top-view images; with --map the terrain store (paging, durable batches).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <vector>
#include <optional>
#include <string>

#include "core/odometry/gnss_from_ins.hpp"
#include "core/odometry/navigation_mode.hpp"
#include "core/pipeline/terrain_pipeline.hpp"
#include "gpu/texture_backend.hpp"

namespace CLI {
class App;
}

namespace terrascope::cli {

struct BuildArgs {
  std::string input;            // KITTI raw drive directory or simulator recording
  double sim_seconds = 0.0;     // > 0: the simulated robot in-process instead
  double camera_rate_hz = 2.0;  // simulator cameras
  std::uint64_t seed = 1;       // simulator world and navigation
  double nav_noise = 1.0;       // simulator GPS/IMU noise scale (0: perfect navigation)
  double speed_mps = 0.0;       // simulator route speed; 0: the default (3.87 m/s, the paper's)
  std::optional<double> voxel_size_m;  // the map's grid; unset: a continued map's, else the default
  std::string out_dir;
  std::string map_path;             // write (or continue) this map file
  double rss_period_s = 30.0;       // resident memory sampled every this many seconds of log
  double texture_version_s = 5.0;   // texture versions kept at most this often per node
  TextureCodec texture_codec = MapWriteConfig{}.texture_codec;
  Durability durability = MapWriteConfig{}.durability;
  std::string top_view_path;
  GroundMethod method = GroundSegmentationConfig{}.method;
  AttitudeSmoothing attitude_smoothing = TrajectoryConfig{}.attitude_smoothing;
  gpu::TextureBackend texture = gpu::TextureBackend::kAuto;
  std::string color_mesh_top_view_path;  // the color mesh's top view, for comparisons
  // What places the sweeps (docs/odometry.md): the source's INS, LiDAR odometry, or both.
  odometry::NavigationMode navigation = odometry::NavigationMode::kAuto;
  odometry::GnssFromIns gnss_from_ins;  // --gnss-from-ins HZ --gnss-sigma M
  std::string trajectory_path;  // the sweeps' poses, TUM format
  bool no_color = false;
  bool quiet = false;
  bool force = false;  // replace an earlier run's outputs in --out
};

// What build and export write into --out (removed first with --force).
const std::vector<std::string>& terrain_output_names();
// Every output of `args` checked before the work starts (core/base/output_paths.hpp).
void check_build_outputs(const BuildArgs& args, const std::vector<std::filesystem::path>& inputs);

void add_build_command(CLI::App& app, BuildArgs& args);
// The terrain options of `build` (what `live` shares with it).
void add_terrain_options(CLI::App& cmd, BuildArgs& args);
int run_build(const BuildArgs& args);
// `build` on an open source (a log, or the robot link in live mode); `also` sees every report.
int build_from_source(BatchSource& source, const BuildArgs& args, SourceMode mode,
                      const std::function<void(const BatchReport&)>& also = {});

}  // namespace terrascope::cli
