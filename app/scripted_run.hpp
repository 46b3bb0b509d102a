#pragma once
// A scripted run of the application (`--screenshot`, `--seek`, `--live-seconds`): play a log to
// its end (a map file: show it), scrub back if asked, save the window and quit; live, run for a
// while, save and quit. It always finishes: a seek past the end clamps to the end and says so,
// and a watchdog gives up — with the reason, exit 1 — when nothing has moved for a while.

#include <optional>
#include <string>

#include "ui/main_window.hpp"

namespace terrascope::app {

struct ScriptedRunOptions {
  std::string screenshot;        // the PNG to save
  std::optional<double> seek_s;  // scrub back to this many seconds into the log first
  bool live = false;             // the robot link: save after live_s
  double live_s = 30.0;
  double watchdog_s = 300.0;  // give up when the view, the map and the session stood still this long
};

// Wires the run to `window` before anything is opened; it ends the Qt event loop itself.
void start_scripted_run(ui::MainWindow& window, const ScriptedRunOptions& options);

// "shown: batch N  voxels M" on standard output (what the tests read).
void print_shown(const ui::MainWindow& window);

}  // namespace terrascope::app
