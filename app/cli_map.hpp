#pragma once
// The map-file commands: `info` (extent, counts, time span, sizes), `verify` (integrity and
// the map's invariants; exit 1 when it finds a problem) and `export` (the terrain exports
// from the store, optionally as it was at a time).

#include <string>

namespace CLI {
class App;
}

namespace terrascope::cli {

struct MapArgs {
  std::string map_path;
  std::string out_dir;
  std::string json_path;
  double at_s = -1.0;  // export: seconds after the map's first batch; < 0: the latest state
  std::string top_view_path;
  bool force = false;  // export: replace the exports in a folder that holds files
};

struct MapCommands {
  MapArgs info, verify, exported;
  CLI::App* info_cmd = nullptr;
  CLI::App* verify_cmd = nullptr;
  CLI::App* export_cmd = nullptr;
};

void add_map_commands(CLI::App& app, MapCommands& commands);
int run_info(const MapArgs& args);
int run_verify(const MapArgs& args);
int run_export(const MapArgs& args);

}  // namespace terrascope::cli
