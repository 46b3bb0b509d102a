#include "app/cli_map.hpp"

#include <cstdio>
#include <iostream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app/cli_output.hpp"
#include "app/cli_build.hpp"
#include "core/base/output_paths.hpp"
#include "core/store/map_grid.hpp"
#include "core/store/map_store.hpp"
#include "core/pipeline/map_export.hpp"

namespace terrascope::cli {

void add_map_commands(CLI::App& app, MapCommands& c) {
  c.info_cmd = app.add_subcommand("info", "Print a map file's extent, counts, time span and sizes");
  c.info_cmd->add_option("map", c.info.map_path, "Map file (.terrain)")->required();
  c.info_cmd->add_option("--json", c.info.json_path, "Also write the numbers as JSON");
  c.verify_cmd = app.add_subcommand("verify", "Check a map file: SQLite integrity, every block decodes, no duplicate "
                                              "voxel keys, every node's texture present (exit 1 on a problem)");
  c.verify_cmd->add_option("map", c.verify.map_path, "Map file (.terrain)")->required();
  c.export_cmd = app.add_subcommand("export", "Write the PLY / glb / OBJ exports of a map file");
  c.export_cmd->add_option("map", c.exported.map_path, "Map file (.terrain)")->required();
  c.export_cmd->add_option("--out", c.exported.out_dir, "Folder for the exports")->required();
  c.export_cmd->add_flag("--force", c.exported.force,
                         "Write into an --out folder that holds files: the exports there are replaced, the rest kept");
  c.export_cmd->add_option("--at", c.exported.at_s, "The terrain as it was this many seconds after the map's first batch")
      ->check(CLI::NonNegativeNumber);
  c.export_cmd->add_option("--top-view", c.exported.top_view_path, "Also write a top-down image (PNG)");
}

namespace {

double seconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }

}  // namespace

int run_info(const MapArgs& args) {
  const MapStore store(args.map_path, MapOpen::kView);
  const MapInfo i = store.info();
  const double km = i.path_length_m / 1000.0;
  std::printf("map %s (schema %d)\n", args.map_path.c_str(), i.schema_version);
  if (i.anchor) std::printf("  anchor      %.8f, %.8f, %.2f m\n", i.anchor->lat_deg, i.anchor->lon_deg, i.anchor->alt_m);
  std::printf("  sessions    %lld, batches %lld, %.1f s of data, %.3f km driven\n", static_cast<long long>(i.sessions),
              static_cast<long long>(i.batches), seconds(i.last_ns - i.first_ns), km);
  // Nodes of the map's own grid; the span in doubles (a damaged index cannot overflow it).
  const double node_m = stored_grid(store).value_or(GridConfig{}).node_size_m();
  auto span_m = [&](std::int32_t lo, std::int32_t hi) { return (static_cast<double>(hi) - lo + 1.0) * node_m; };
  std::printf("  extent      nodes (%d, %d) to (%d, %d): %.1f m x %.1f m\n", i.min_node.x, i.min_node.y, i.max_node.x,
              i.max_node.y, span_m(i.min_node.x, i.max_node.x), span_m(i.min_node.y, i.max_node.y));
  std::printf("  voxels      %lld (%lld ground) in %lld nodes\n", static_cast<long long>(i.voxels),
              static_cast<long long>(i.ground_voxels), static_cast<long long>(i.nodes));
  std::printf("  textures    %lld nodes, %lld versions\n", static_cast<long long>(i.textures),
              static_cast<long long>(i.texture_versions));
  auto mb = [](std::int64_t b) { return static_cast<double>(b) / 1e6; };
  std::printf("  sizes       file %.1f MB: voxels %.1f MB, colors %.1f MB, latest textures %.1f MB, older versions %.1f MB\n",
              mb(i.file_bytes), mb(i.voxel_bytes), mb(i.color_bytes), mb(i.latest_texture_bytes),
              mb(i.older_texture_bytes));
  if (km > 0) std::printf("  per km      %.1f MB\n", mb(i.file_bytes) / km);
  if (!args.json_path.empty()) {
    nlohmann::json j;
    j["schema_version"] = i.schema_version;
    j["sessions"] = i.sessions;
    j["batches"] = i.batches;
    j["first_s"] = seconds(i.first_ns);
    j["last_s"] = seconds(i.last_ns);
    j["path_length_m"] = i.path_length_m;
    j["voxels"] = i.voxels;
    j["ground_voxels"] = i.ground_voxels;
    j["nodes"] = i.nodes;
    j["textures"] = i.textures;
    j["texture_versions"] = i.texture_versions;
    j["min_node"] = {i.min_node.x, i.min_node.y};
    j["max_node"] = {i.max_node.x, i.max_node.y};
    j["bytes"] = {{"file", i.file_bytes},
                  {"voxels", i.voxel_bytes},
                  {"colors", i.color_bytes},
                  {"latest_textures", i.latest_texture_bytes},
                  {"older_textures", i.older_texture_bytes}};
    write_text_file(args.json_path, j.dump(2));
  }
  return 0;
}

int run_verify(const MapArgs& args) {
  const MapStore store(args.map_path, MapOpen::kView);
  const VerifyReport r = store.verify();
  for (const std::string& p : r.problems) std::printf("problem: %s\n", p.c_str());
  std::printf("%s: %s (%lld voxels, %lld textures checked)\n", args.map_path.c_str(), r.ok() ? "ok" : "PROBLEMS",
              static_cast<long long>(r.voxels_checked), static_cast<long long>(r.textures_checked));
  return r.ok() ? 0 : 1;
}

int run_export(const MapArgs& args) {
  const MapStore store(args.map_path, MapOpen::kView);
  const std::vector<std::filesystem::path> inputs{args.map_path};
  prepare_output_folder(args.out_dir, inputs, args.force, terrain_output_names());
  if (!args.top_view_path.empty()) check_output_file(args.top_view_path, inputs);
  MapMoment at;
  if (args.at_s >= 0) at.seconds_after_start = args.at_s;
  const MapExportCounts n = export_map(store, at, args.out_dir, MapExportOptions{.top_view_path = args.top_view_path});
  std::printf("%s at %s: %zu voxels (%zu ground), %zu nodes, %zu textures\n", args.map_path.c_str(),
              args.at_s < 0 ? "the end" : (std::to_string(args.at_s) + " s").c_str(), n.voxels, n.ground_voxels, n.nodes,
              n.textures);
  return 0;
}

}  // namespace terrascope::cli
