#include "app/cli_build.hpp"

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <vector>

#include <CLI/CLI.hpp>

#include "app/cli_output.hpp"
#include "core/build_summary.hpp"
#include "core/error.hpp"
#include "core/gltf_export.hpp"
#include "core/kitti_raw_reader.hpp"
#include "core/sim/drives.hpp"
#include "core/terrain_pipeline.hpp"
#include "core/terrain_ply.hpp"
#include "core/obj_export.hpp"
#include "core/top_view.hpp"
#include "gpu/texture_backend.hpp"

namespace terrascope::cli {
namespace fs = std::filesystem;

void add_build_command(CLI::App& app, BuildArgs& args) {
  CLI::App* cmd =
      app.add_subcommand("build", "Build the terrain (PDB voxels, MDB ground mesh) from a log and export it");
  auto* input = cmd->add_option("input", args.input, "KITTI raw drive directory or simulator recording");
  auto* sim = cmd->add_option("--sim", args.sim_seconds, "Run the simulated robot in-process for SECONDS instead")
                  ->check(CLI::PositiveNumber);
  input->excludes(sim);
  cmd->add_option("--out", args.out_dir, "Folder for voxels.ply, ground.glb and summary.json")->required();
  cmd->add_option("--top-view", args.top_view_path, "Also write an orthographic top-down image (PNG)");
  cmd->add_option("--method", args.method, "Ground segmentation: local (default) or paper (global histogram)")
      ->check(CLI::IsMember({"local", "paper"}));
  cmd->add_option("--camera-rate", args.camera_rate_hz, "Simulator camera rate in Hz")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", args.seed, "Simulator world and navigation seed");
  cmd->add_option("--texture", args.texture,
                  "Node textures painted by the GL compute shader (gl), the CPU (cpu), GL when a GL 4.3 context can "
                  "be had (auto, the default), or not at all (off: the color mesh only)")
      ->check(CLI::IsMember({"cpu", "gl", "auto", "off"}));
  cmd->add_option("--color-mesh-top-view", args.color_mesh_top_view_path,
                  "Also write the top view of the color mesh (one color per vertex), for comparison");
  cmd->add_flag("--no-color", args.no_color, "Do not project voxels and vertices into the camera images");
  cmd->add_flag("-q,--quiet", args.quiet, "Print only the summary");
}

namespace {

std::unique_ptr<BatchSource> open_source(const BuildArgs& args) {
  if (args.sim_seconds > 0.0) {
    sim::SimConfig config = *sim::standard_drive("default", args.seed, args.sim_seconds);
    config.render_cameras = !args.no_color;
    config.camera_rate_hz = args.camera_rate_hz;
    return std::make_unique<sim::SimSource>(config);
  }
  return std::make_unique<KittiRawReader>(args.input, KittiReaderOptions{.load_images = !args.no_color});
}

}  // namespace

int run_build(const BuildArgs& args) {
  if (args.input.empty() && args.sim_seconds <= 0.0) {
    std::cerr << "build: give a KITTI drive directory, a recording or --sim SECONDS\n";
    return 2;
  }
  const fs::path out_dir(args.out_dir);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw IoError(out_dir.string() + ": cannot create the output folder: " + ec.message());

  std::unique_ptr<BatchSource> source = open_source(args);
  PipelineConfig config;
  config.terrain.color = !args.no_color;
  config.terrain.segmentation.method =
      args.method == "paper" ? GroundMethod::kGlobalHistogram : GroundMethod::kLocalHistogram;
  const bool texturing = !args.no_color && args.texture != "off";
  if (texturing) {
    config.make_painter = gpu::texture_painter_factory(*gpu::parse_texture_backend(args.texture),
                                                       [](const std::string& m) { std::fprintf(stderr, "%s\n", m.c_str()); });
  }
  TerrainPipeline pipeline(*source, config);

  BuildSummary summary;
  summary.source = source->name();
  const PipelineTotals totals = pipeline.run([&](const BatchReport& report) {
    summary.add(report);
    if (!args.quiet) std::printf("%s\n", format_build_line(report, summary.first_stamp_ns).c_str());
  });
  summary.wall_s = totals.wall_s;
  summary.batches_dropped = totals.batches_dropped;
  const TerrainBuilder& terrain = pipeline.terrain();
  summary.nodes = terrain.mdb().nodes().size();
  for (const auto& [key, node] : terrain.mdb().nodes())
    summary.ground_cells += static_cast<std::size_t>(node.measured_cells);
  summary.warnings = source->diagnostics().total() + pipeline.diagnostics().total();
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

  // Exports: every voxel (PDB chunks and the ground voxels of the MDB nodes), the node meshes.
  std::vector<std::span<const ColoredVoxel>> voxels;
  std::vector<std::span<const ColoredVoxel>> nonground;
  for (const auto& [key, chunk] : terrain.pdb().chunks()) {
    voxels.emplace_back(chunk.voxels);
    nonground.emplace_back(chunk.voxels);
  }
  for (const auto& [key, node] : terrain.mdb().nodes()) voxels.emplace_back(node.voxels);
  std::vector<NodeMesh> meshes;
  meshes.reserve(terrain.mdb().nodes().size());
  for (const auto& [key, node] : terrain.mdb().nodes()) meshes.push_back(terrain.mdb().build_mesh(key));

  const double cell = config.terrain.mesh.cell_size_m;
  write_terrain_ply(out_dir / "voxels.ply", voxels);
  std::printf("wrote %s\n", (out_dir / "voxels.ply").c_str());
  if (texturing) {
    write_ground_glb(out_dir / "ground.glb", meshes, &tdb, GlbOptions{.cell_size_m = cell});
    write_ground_glb(out_dir / "ground-colormesh.glb", meshes);
    const ObjFiles obj = write_ground_obj(out_dir, meshes, &tdb, ObjOptions{.cell_size_m = cell});
    std::printf("wrote %s (textured), %s, %s + %s + %zu textures\n", (out_dir / "ground.glb").c_str(),
                (out_dir / "ground-colormesh.glb").c_str(), obj.obj.c_str(), obj.mtl.c_str(), obj.texture_files);
  } else {
    write_ground_glb(out_dir / "ground.glb", meshes);
    std::printf("wrote %s (color mesh)\n", (out_dir / "ground.glb").c_str());
  }
  write_text_file(out_dir / "summary.json", summary.to_json());
  std::printf("wrote %s\n", (out_dir / "summary.json").c_str());
  if (!args.top_view_path.empty()) {
    TopViewOptions options;
    if (texturing) options.textures = &tdb, options.cell_size_m = cell;
    write_top_view_png(args.top_view_path, render_top_view(meshes, nonground, options));
    std::printf("wrote %s%s\n", args.top_view_path.c_str(), texturing ? " (textures)" : "");
  }
  if (!args.color_mesh_top_view_path.empty()) {
    write_top_view_png(args.color_mesh_top_view_path, render_top_view(meshes, nonground, TopViewOptions{}));
    std::printf("wrote %s (color mesh)\n", args.color_mesh_top_view_path.c_str());
  }
  return 0;
}

}  // namespace terrascope::cli
