#pragma once
// `terrascope-cli live --connect HOST`: the headless live pipeline — connects to a robot (or
// terrascope-sim serve), receives its link and maps it like `build` maps a log (live mode: a
// batch the pipeline cannot keep up with is dropped, oldest first, and counted), printing the
// link's health as it goes and in the end.

#include <cstdint>
#include <string>

#include "app/cli_build.hpp"
#include "core/link/robot_profile.hpp"

namespace CLI {
class App;
}

namespace terrascope::cli {

struct LiveArgs {
  BuildArgs build;
  std::string host;
  std::string listen_host;   // empty: the local address that faces the robot
  std::string profile_path;  // otherwise the robot's, from its stream
  std::string key_path;      // otherwise the profile's key_file
  double seconds = 0.0;      // of data; 0: until the link goes quiet
  double idle_end_s = 10.0;
  double first_batch_timeout_s = 30.0;
  LinkPorts ports;
  std::string record_dir;  // record everything received here (a link recording)
};

CLI::App* add_live_command(CLI::App& app, LiveArgs& args);
int run_live(const LiveArgs& args);

}  // namespace terrascope::cli
