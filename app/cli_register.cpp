#include "app/cli_register.hpp"

#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include <CLI/CLI.hpp>

#include "app/cli_enum_options.hpp"
#include "app/cli_output.hpp"
#include "core/odometry/navigated_source.hpp"
#include "core/base/output_paths.hpp"
#include "core/pipeline/source_registry.hpp"
#include "core/export/ply_writer.hpp"
#include "core/pipeline/registration_run.hpp"
#include "sim/sim_source.hpp"

namespace terrascope::cli {

void add_register_command(CLI::App& app, RegisterArgs& args) {
  CLI::App* cmd = app.add_subcommand("register", "Register LiDAR sweeps into the voxel flag map (Eq. 1, Eq. 2)");
  auto* input = cmd->add_option("input", args.input, "The log to register: " + accepted_logs());
  auto* sim = cmd->add_option("--sim", args.sim_seconds, "Run the simulated robot in-process for SECONDS instead")
                  ->check(CLI::PositiveNumber);
  input->excludes(sim);
  cmd->add_option("--json", args.json_path, "Write the summary as JSON to this file");
  cmd->add_option("--export-ply", args.ply_path, "Write the registered voxels as binary PLY");
  cmd->add_option("--voxel-size", args.voxel_size_m, "Voxel size in metres (default 0.1)")->check(CLI::PositiveNumber);
  add_navigation_option(*cmd, args.navigation);
  cmd->add_option("--trajectory", args.trajectory_path,
                  "Also write the sweeps' poses to this file (TUM: t x y z qx qy qz qw per mapped sweep)");
  cmd->add_flag("-q,--quiet", args.quiet, "Print only the summary");
}

int run_register(const RegisterArgs& args) {
  if (args.input.empty() && args.sim_seconds <= 0.0) {
    std::cerr << "register: give a log (" << accepted_logs() << ") or --sim SECONDS\n";
    return 2;
  }
  // The outputs can be written, before any work.
  const std::vector<std::filesystem::path> inputs =
      args.input.empty() ? std::vector<std::filesystem::path>{} : std::vector<std::filesystem::path>{args.input};
  for (const std::string& file : {args.json_path, args.ply_path, args.trajectory_path}) {
    if (!file.empty()) check_output_file(file, inputs);
  }
  std::unique_ptr<BatchSource> source;
  if (args.sim_seconds > 0.0) {
    sim::SimConfig config;
    config.duration_s = args.sim_seconds;
    config.render_cameras = false;  // registration uses the LiDAR and the navigation only
    source = std::make_unique<sim::SimSource>(config);
  } else {
    // Which source reads the input, as the application decides (core/pipeline/source_registry.hpp).
    source = open_log(args.input, SourceOptions{.load_images = false});
  }

  // LiDAR odometry in front of registration when --navigation asks (or auto finds no INS).
  odometry::NavigatedSource navigated(*source, args.navigation);
  if (const std::string missing = navigated.missing_navigation(); !missing.empty()) {
    std::fprintf(stderr, "register: %s\n", missing.c_str());
    return 2;
  }
  RegistrationRunOptions options;
  options.keep_trajectory = !args.trajectory_path.empty();
  if (args.voxel_size_m > 0.0) apply_grid(GridConfig{.voxel_size_m = args.voxel_size_m}, options.registration);
  options.keep_voxels = !args.ply_path.empty();
  const auto result = run_registration(navigated, options, [&](const BatchLine& line) {
    if (!args.quiet) std::printf("%s\n", format_batch_line(line).c_str());
  });

  for (const std::string& m : source->diagnostics().messages()) std::fprintf(stderr, "warning: %s\n", m.c_str());
  std::printf("%s", result.summary.to_text().c_str());

  std::printf("%s", navigated.summary().c_str());
  if (!args.trajectory_path.empty()) {
    write_tum_trajectory(args.trajectory_path, result.anchor, result.trajectory);
    std::printf("wrote %s\n", args.trajectory_path.c_str());
  }
  if (!args.json_path.empty()) write_text_file(args.json_path, result.summary.to_json());
  if (!args.ply_path.empty()) {
    write_voxels_ply(args.ply_path, result.voxels);
    std::printf("wrote %zu voxels to %s\n", result.voxels.size(), args.ply_path.c_str());
  }
  return 0;
}

}  // namespace terrascope::cli
