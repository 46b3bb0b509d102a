// terrascope-cli: the headless tool — register, build, live, the map commands (info, verify,
// export), the evaluations and gl-info.

#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>

#include "app/cli_build.hpp"
#include "app/cli_eval_ground.hpp"
#include "app/cli_eval_odometry.hpp"
#include "app/cli_eval_texture.hpp"
#include "app/cli_live.hpp"
#include "app/cli_map.hpp"
#include "app/cli_register.hpp"
#include "app/program_main.hpp"
#include "core/base/allocator_tuning.hpp"
#include "core/base/error.hpp"
#include "gpu/headless_gl_context.hpp"

namespace {

int run_gl_info() {
  auto context = terrascope::gpu::HeadlessGlContext::create();
  const auto info = context->info();
  std::printf("vendor    %s\nrenderer  %s\nversion   %s (%d.%d)\ncompute   max %d invocations per work group\n",
              info.vendor.c_str(), info.renderer.c_str(), info.version.c_str(), info.major, info.minor,
              info.max_compute_work_group_invocations);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  terrascope::configure_allocator_for_streaming();
  CLI::App app{"Terrascope headless tool", "terrascope-cli"};
  app.option_defaults()->always_capture_default();  // every option's help shows its default
  app.require_subcommand(1);
  terrascope::cli::RegisterArgs register_args;
  terrascope::cli::add_register_command(app, register_args);
  terrascope::cli::BuildArgs build_args;
  terrascope::cli::add_build_command(app, build_args);
  terrascope::cli::EvalGroundArgs eval_ground_args;
  terrascope::cli::add_eval_ground_command(app, eval_ground_args);
  terrascope::cli::EvalOdometryArgs eval_odometry_args;
  terrascope::cli::add_eval_odometry_command(app, eval_odometry_args);
  terrascope::cli::EvalTextureArgs eval_texture_args;
  terrascope::cli::add_eval_texture_command(app, eval_texture_args);
  terrascope::cli::LiveArgs live_args;
  CLI::App* live = terrascope::cli::add_live_command(app, live_args);
  terrascope::cli::MapCommands map_commands;
  terrascope::cli::add_map_commands(app, map_commands);
  CLI::App* gl_info = app.add_subcommand("gl-info", "Create the headless GL compute context and print its version");
  if (const auto code = terrascope::cli::parse_command_line(app, argc, argv)) return *code;

  return terrascope::cli::run_reporting([&] {
    if (app.got_subcommand("register")) return terrascope::cli::run_register(register_args);
    if (app.got_subcommand("build")) return terrascope::cli::run_build(build_args);
    if (app.got_subcommand("eval-ground")) return terrascope::cli::run_eval_ground(eval_ground_args);
    if (app.got_subcommand("eval-odometry")) return terrascope::cli::run_eval_odometry(eval_odometry_args);
    if (app.got_subcommand("eval-texture")) return terrascope::cli::run_eval_texture(eval_texture_args);
    if (app.got_subcommand(gl_info)) return run_gl_info();
    if (app.got_subcommand(live)) return terrascope::cli::run_live(live_args);
    if (app.got_subcommand(map_commands.info_cmd)) return terrascope::cli::run_info(map_commands.info);
    if (app.got_subcommand(map_commands.verify_cmd)) return terrascope::cli::run_verify(map_commands.verify);
    if (app.got_subcommand(map_commands.export_cmd)) return terrascope::cli::run_export(map_commands.exported);
    return terrascope::cli::kExitOk;
  });
}
