#include "app/cli_build.hpp"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/export/terrain_exports.hpp"
#include "core/export/tum_trajectory.hpp"
#include "core/odometry/navigated_source.hpp"
#include "app/cli_output.hpp"
#include "app/cli_enum_options.hpp"
#include "core/pipeline/build_summary.hpp"
#include "core/base/error.hpp"
#include "core/base/output_paths.hpp"
#include "core/pipeline/source_registry.hpp"
#include "sim/drives.hpp"
#include "core/pipeline/terrain_pipeline.hpp"
#include "core/base/process_memory.hpp"
#include "core/pipeline/map_export.hpp"
#include "gpu/texture_backend.hpp"

namespace terrascope::cli {
namespace fs = std::filesystem;

void add_terrain_options(CLI::App& cmd, BuildArgs& args) {
  auto* out = cmd.add_option("--out", args.out_dir,
                             "Folder for voxels.ply, ground.glb and summary.json (--out or --map is required)");
  auto* map = cmd.add_option("--map", args.map_path,
                             "Write the map to this terrain store (created, or continued when it holds a map); "
                             "memory stays flat, nodes are paged (--out or --map is required)");
  cmd.callback([out, map] {
    if (out->count() == 0 && map->count() == 0) throw CLI::RequiredError("--out or --map");
  });
  cmd.add_flag("--force", args.force,
               "Write into an --out folder that holds files: what build writes there is replaced, the rest kept");
  cmd.add_option("--voxel-size", args.voxel_size_m,
                 "Voxel size μ in metres, the map's grid (default 0.1; a continued map keeps its own)")
      ->check(CLI::Range(0.02, 1.0));
  cmd.add_option("--rss-every", args.rss_period_s, "Sample resident memory every this many seconds of log")
      ->check(CLI::PositiveNumber);
  cmd.add_option("--texture-versions", args.texture_version_s,
                 "Keep a node texture version at most this often (seconds) in the map")
      ->check(CLI::PositiveNumber);
  add_texture_codec_option(cmd, args.texture_codec);
  add_durability_option(cmd, args.durability);
  cmd.add_option("--top-view", args.top_view_path, "Also write an orthographic top-down image (PNG)");
  add_ground_method_option(cmd, args.method);
  add_attitude_smoothing_option(cmd, args.attitude_smoothing);
  add_navigation_option(cmd, args.navigation);
  cmd.add_option("--gnss-from-ins", args.gnss_from_ins.rate_hz,
                 "Turn the source's INS into GNSS fixes at this rate (Hz) before mapping: position only, with "
                 "--gnss-sigma of noise (to try the fusion on a log with an INS)")
      ->check(CLI::Range(0.01, 100.0));
  cmd.add_option("--gnss-sigma", args.gnss_from_ins.sigma_m, "The noise (m, per axis) of --gnss-from-ins's fixes")
      ->check(CLI::Range(0.0, 100.0));
  cmd.add_option("--trajectory", args.trajectory_path,
                 "Also write the sweeps' poses to this file (TUM: t x y z qx qy qz qw per mapped sweep)");
  add_texture_option(cmd, args.texture,
                     "Node textures painted by the GL compute shader (gl), the CPU (cpu), GL when a GL 4.3 context "
                     "can be had (auto, the default), or not at all (off: the color mesh only)");
  cmd.add_option("--color-mesh-top-view", args.color_mesh_top_view_path,
                 "Also write the top view of the color mesh (one color per vertex), for comparison");
  cmd.add_flag("--no-color", args.no_color, "Do not project voxels and vertices into the camera images");
  cmd.add_flag("-q,--quiet", args.quiet, "Print only the summary");
}

void add_build_command(CLI::App& app, BuildArgs& args) {
  CLI::App* cmd =
      app.add_subcommand("build", "Build the terrain (PDB voxels, MDB ground mesh) from a log and export it");
  auto* input = cmd->add_option("input", args.input, "The log to map: " + accepted_logs());
  auto* sim = cmd->add_option("--sim", args.sim_seconds, "Run the simulated robot in-process for SECONDS instead")
                  ->check(CLI::PositiveNumber);
  input->excludes(sim);
  add_terrain_options(*cmd, args);
  cmd->add_option("--camera-rate", args.camera_rate_hz, "Simulator camera rate in Hz")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", args.seed, "Simulator world and navigation seed");
  // Not --speed: that is the application's playback factor.
  cmd->add_option("--robot-speed", args.speed_mps, "Simulator route speed in m/s (default 3.87, at most 8)")
      ->check(CLI::Range(0.5, 8.0));
  cmd->add_option("--nav-noise", args.nav_noise, "Scale the simulated GPS/IMU noise (1: the default, 0: none)")
      ->check(CLI::NonNegativeNumber);
}

namespace {

// The simulator in-process, or the log at args.input, of the kind the registry said it is.
std::unique_ptr<BatchSource> open_source(const BuildArgs& args, std::optional<InputKind> kind) {
  if (!kind) {
    sim::SimConfig config = *sim::standard_drive("default", args.seed, args.sim_seconds);
    config.render_cameras = !args.no_color;
    config.camera_rate_hz = args.camera_rate_hz;
    if (args.speed_mps > 0.0) config.vehicle.route_speed_mps = args.speed_mps;
    config.nav.position_sigma_m *= args.nav_noise;
    config.nav.altitude_sigma_m *= args.nav_noise;
    config.nav.attitude_sigma_rad *= args.nav_noise;
    return std::make_unique<sim::SimSource>(config);
  }
  if (!args.quiet) {
    std::printf("input: %s (%s)\n", args.input.c_str(), std::string(input_kind_info(*kind).name).c_str());
  }
  return open_log(*kind, args.input, SourceOptions{.load_images = !args.no_color});
}

void sample_memory(BuildSummary& summary, const BatchReport* report) {
  if (const auto rss = resident_set_bytes()) {
    summary.rss_mb.emplace_back(summary.log_duration_s, static_cast<double>(*rss) / 1e6);
    summary.heap_mb.push_back(static_cast<double>(heap_in_use_bytes()) / 1e6);
    summary.embree_mb.push_back(static_cast<double>(embree_bytes_in_use()) / 1e6);
    BuildSummary::Residency r;
    if (report != nullptr) {
      r.pdb_mb = static_cast<double>(report->terrain.pdb_bytes) / 1e6;
      r.mdb_mb = static_cast<double>(report->terrain.mdb_bytes) / 1e6;
      r.nodes = report->store.paging.resident_nodes;
      r.textures = report->store.paging.resident_textures;
      r.texture_queue_mb = static_cast<double>(report->store.paging.texture_bytes_queued) / 1e6;
      r.keys_mb = static_cast<double>(report->store.paging.key_bytes) / 1e6;
      r.pending_mb = static_cast<double>(report->store.paging.pending_bytes) / 1e6;
    } else if (!summary.residency.empty()) {
      r = summary.residency.back();
    }
    summary.residency.push_back(r);
  }
}

}  // namespace

const std::vector<std::string>& terrain_output_names() {
  static const std::vector<std::string> names{"voxels.ply", "ground.glb", "ground-colormesh.glb", "ground.obj",
                                              "ground.mtl", "textures", "summary.json", "link.json"};
  return names;
}

void check_build_outputs(const BuildArgs& args, const std::vector<fs::path>& inputs) {
  if (!args.out_dir.empty()) prepare_output_folder(args.out_dir, inputs, args.force, terrain_output_names());
  for (const std::string& file : {args.map_path, args.top_view_path, args.color_mesh_top_view_path, args.trajectory_path}) {
    if (!file.empty()) check_output_file(file, inputs);
  }
}

int run_build(const BuildArgs& args) {
  if (args.input.empty() && args.sim_seconds <= 0.0) {
    std::cerr << "build: give a log (" << accepted_logs() << ") or --sim SECONDS\n";
    return 2;
  }
  // Which source reads the input, as the application decides (core/pipeline/source_registry.hpp),
  // and every output can be written: both before any work.
  std::optional<InputKind> kind;
  if (!args.input.empty()) kind = identify_input(args.input);
  check_build_outputs(args, kind ? std::vector<fs::path>{args.input} : std::vector<fs::path>{});
  std::unique_ptr<BatchSource> source = open_source(args, kind);
  // A log of a kind that holds no camera images maps without a texture stage, as the application
  // plays it.
  if (kind && !input_kind_info(*kind).cameras) {
    BuildArgs lidar_only = args;
    lidar_only.texture = gpu::TextureBackend::kOff;
    return build_from_source(*source, lidar_only, SourceMode::kLog);
  }
  return build_from_source(*source, args, SourceMode::kLog);
}

int build_from_source(BatchSource& source_ref, const BuildArgs& args, SourceMode mode,
                      const std::function<void(const BatchReport&)>& also) {
  const fs::path out_dir(args.out_dir);
  // LiDAR odometry in front of the pipeline; with an INS (auto, ins) it hands the batches on
  // untouched.
  odometry::NavigatorConfig navigator;
  navigator.gnss_from_ins = args.gnss_from_ins;
  navigator.gnss_from_ins.seed = args.seed;
  odometry::NavigatedSource navigated(source_ref, args.navigation, navigator);
  BatchSource* source = &navigated;
  if (mode == SourceMode::kLog) {
    if (const std::string missing = navigated.missing_navigation(); !missing.empty()) {
      std::fprintf(stderr, "build: %s\n", missing.c_str());
      return 2;
    }
  }
  std::vector<TrajectoryEntry> trajectory;

  PipelineConfig config;
  config.mode = mode;
  if (args.voxel_size_m) config.grid = GridConfig{.voxel_size_m = *args.voxel_size_m};
  config.terrain.color = !args.no_color;
  config.terrain.segmentation.method = args.method;
  config.registration.trajectory.attitude_smoothing = args.attitude_smoothing;
  const bool texturing = !args.no_color && args.texture != gpu::TextureBackend::kOff;
  if (texturing) {
    config.make_painter = gpu::texture_painter_factory(args.texture,
                                                       [](const std::string& m) { std::fprintf(stderr, "%s\n", m.c_str()); });
  }
  if (!args.map_path.empty()) {
    StoreConfig store;
    store.path = args.map_path;
    store.source_name = source->name();
    store.write.texture_version_period_ns = static_cast<std::int64_t>(args.texture_version_s * 1e9);
    store.write.texture_codec = args.texture_codec;
    store.write.durability = args.durability;
    config.store = store;
  }
  TerrainPipeline pipeline(*source, config);

  BuildSummary summary;
  summary.source = source->name();
  summary.map_path = args.map_path;
  double next_rss_s = 0.0;
  const PipelineTotals totals = pipeline.run([&](const BatchReport& report) {
    summary.add(report);
    if (!args.trajectory_path.empty()) trajectory.push_back(trajectory_entry(report.registration, report.source.placement.by));
    if (!args.quiet) std::printf("%s\n", format_build_line(report, summary.first_stamp_ns, summary.voxels_registered).c_str());
    if (report.store.durable && !args.quiet) {
      // What a supervisor (or the crash test) may rely on: this batch is in the map file.
      std::printf("durable %lld\n", static_cast<long long>(report.store.map_index));
      std::fflush(stdout);
    }
    if (also) also(report);
    if (summary.log_duration_s >= next_rss_s) {
      sample_memory(summary, &report);
      next_rss_s += args.rss_period_s;
    }
  });
  sample_memory(summary, nullptr);
  summary.store_queue_high_water = totals.store_queue_high_water;
  summary.store_queue_waits = totals.store_queue_waits;
  summary.wall_s = totals.wall_s;
  summary.batches_dropped = totals.batches_dropped;
  const TerrainBuilder& terrain = pipeline.terrain();
  summary.nodes = terrain.mdb().nodes().size();
  for (const auto& [key, node] : terrain.mdb().nodes())
    summary.ground_cells += static_cast<std::size_t>(node.measured_cells);
  summary.warnings = source->diagnostics().total() + pipeline.diagnostics().total();
  // With a map, memory holds only the resident nodes: the totals and the exports come from the store.
  std::optional<MapStore> store;
  if (!args.map_path.empty()) {
    store.emplace(args.map_path, MapOpen::kView);
    summary.nodes = store->node_keys().size();
  }
  const TextureDatabase& tdb = pipeline.tdb();
  summary.painter = totals.painter;
  summary.tdb_textures = tdb.size();
  summary.tdb_bytes = tdb.texel_bytes();
  for (const auto& [key, texture] : tdb.textures()) summary.tdb_observed_texels += observed_texels(texture);
  summary.raw_image_bytes = terrain.raw_image_bytes();

  for (const std::string& m : source->diagnostics().messages()) std::fprintf(stderr, "warning: %s\n", m.c_str());
  for (const std::string& m : pipeline.diagnostics().messages()) std::fprintf(stderr, "warning: %s\n", m.c_str());
  if (config.terrain.color && terrain.camera_batches() > 0) {
    const auto& cameras = source->rig() ? source->rig()->cameras : std::vector<CameraCalibration>{};
    for (std::size_t c = 0; c < cameras.size(); ++c) {
      const std::size_t n = c < terrain.colored_by_camera().size() ? terrain.colored_by_camera()[c] : 0;
      if (n == 0) {
        std::fprintf(stderr, "warning: camera %s colored no voxel in %zu batches with images: check its calibration\n",
                     cameras[c].name.c_str(), terrain.camera_batches());
      }
    }
  }
  std::printf("%s", summary.to_text().c_str());
  std::printf("%s", navigated.summary().c_str());
  if (!args.trajectory_path.empty()) {
    const auto& world = pipeline.registration().world();
    write_tum_trajectory(args.trajectory_path, world ? std::optional<Geodetic>(world->anchor()) : std::nullopt, trajectory);
    std::printf("wrote %s\n", args.trajectory_path.c_str());
  }

  if (!args.out_dir.empty()) write_text_file(out_dir / "summary.json", summary.to_json());
  if (!args.out_dir.empty()) std::printf("wrote %s\n", (out_dir / "summary.json").c_str());
  if (args.out_dir.empty()) return 0;

  // Exports: every voxel (PDB chunks and the ground voxels of the MDB nodes), the node meshes —
  // from memory, or with a map from the store (memory holds only the resident nodes).
  TerrainExport e;
  e.top_view_path = args.top_view_path;
  e.color_mesh_top_view_path = args.color_mesh_top_view_path;
  if (args.map_path.empty()) {
    for (const auto& [key, chunk] : terrain.pdb().chunks()) e.nonground.emplace_back(chunk.voxels);
    e.mdb = &terrain.mdb();
    e.tdb = texturing ? &tdb : nullptr;
    write_terrain_exports(out_dir, e);
    return 0;
  }
  export_map(*store, MapMoment{}, out_dir,
             MapExportOptions{.textures = texturing ? MapTextures::kAlways : MapTextures::kNever,
                              .top_view_path = args.top_view_path,
                              .color_mesh_top_view_path = args.color_mesh_top_view_path});
  return 0;
}

}  // namespace terrascope::cli
