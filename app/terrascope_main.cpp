// terrascope: the operator application. With no arguments it starts the simulated robot on
// loopback and connects to it, ready to drive (W/A/S/D or the arrows; Esc stops); --connect
// drives a real robot; --sim plays a simulated drive as a log; given a KITTI raw drive, a
// recording, a capture or a map file, it opens that. --screenshot makes a scripted run: play to
// the end (and optionally scrub back to --seek) — or, live, run --live-seconds — save the
// window as a PNG and quit.

#include <QApplication>
#include <QScreen>
#include <QString>
#include <QTimer>
#include <cstdio>
#include <string>

#include <CLI/CLI.hpp>

#include "app/cli_enum_options.hpp"
#include "app/program_main.hpp"
#include "app/scripted_run.hpp"
#include "core/base/allocator_tuning.hpp"
#include "core/pipeline/source_registry.hpp"
#include "ui/main_window.hpp"
#include "ui/vtk_view_widget.hpp"

int main(int argc, char** argv) {
  terrascope::configure_allocator_for_streaming();
  CLI::App app{"Terrascope: live photo-textured terrain for robot operators", "terrascope"};
  app.option_defaults()->always_capture_default();  // every option's help shows its default
  std::string input, screenshot;
  terrascope::gpu::TextureBackend texture = terrascope::gpu::TextureBackend::kAuto;
  double sim_seconds = 120.0, speed = 1.0, seek_s = -1.0;
  app.add_option("input", input, "What to open: " + terrascope::accepted_inputs());
  auto* sim_option = app.add_option("--sim", sim_seconds, "Play a simulated drive of this many seconds as a log")
                         ->check(CLI::PositiveNumber);
  std::string connect_host, profile, key;
  double live_seconds = 30.0;
  auto* connect_option = app.add_option("--connect", connect_host, "Connect to the robot at this address (live)");
  app.add_option("--profile", profile, "With --connect: the robot profile (otherwise the robot's own)");
  app.add_option("--key", key, "With --connect: the robot's link key file, mode 0600 (otherwise the profile's key_file)");
  app.add_option("--live-seconds", live_seconds, "Live, with --screenshot: run this many seconds, then save")
      ->check(CLI::PositiveNumber);
  terrascope::cli::add_texture_option(app, texture, "Texture painter: auto, gl, cpu or off");
  app.add_option("--speed", speed, "Playback speed, times real time (0.25 to 8)")->check(CLI::Range(0.25, 8.0));
  app.add_option("--screenshot", screenshot, "Play to the end, save the window to this PNG and quit");
  app.add_option("--seek", seek_s,
                 "With --screenshot: scrub back to this many seconds into the log first (past the end: the end)")
      ->check(CLI::NonNegativeNumber);
  double watchdog_s = terrascope::app::ScriptedRunOptions{}.watchdog_s;
  app.add_option("--watchdog", watchdog_s,
                 "With --screenshot: give up (exit 1) when nothing has moved for this many seconds")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  std::string camera, coloring;
  app.add_option("--camera", camera, "View: chase, top or orbit")->check(CLI::IsMember({"chase", "top", "orbit"}));
  app.add_option("--coloring", coloring, "Ground: texture, colormesh, height or class")
      ->check(CLI::IsMember({"texture", "colormesh", "height", "class"}));
  if (const auto code = terrascope::cli::parse_command_line(app, argc, argv)) return *code;
  return terrascope::cli::run_reporting([&] {
    terrascope::ui::VtkViewWidget::set_default_surface_format();
    QApplication qapp(argc, argv);
    QApplication::setOrganizationName(QStringLiteral("Terrascope"));
    QApplication::setApplicationName(QStringLiteral("terrascope"));
    terrascope::ui::MainWindow window;
    window.quiet_errors = !screenshot.empty();
    if (!camera.empty()) {
      window.scene()->set_camera_mode(camera == "top"     ? terrascope::ui::CameraMode::kTop
                                      : camera == "orbit" ? terrascope::ui::CameraMode::kOrbit
                                                          : terrascope::ui::CameraMode::kChase);
    }
    if (!coloring.empty()) {
      using terrascope::ui::GroundColoring;
      window.scene()->set_coloring(coloring == "colormesh" ? GroundColoring::kColorMesh
                                   : coloring == "height"  ? GroundColoring::kHeight
                                   : coloring == "class"   ? GroundColoring::kClass
                                                           : GroundColoring::kTexture);
    }
    window.show();

    const terrascope::ui::OpenOptions options{.texture = texture, .speed = speed, .autoplay = true};
    const bool live = input.empty() && sim_option->count() == 0;
    if (!screenshot.empty()) {
      terrascope::app::ScriptedRunOptions run{
          .screenshot = screenshot, .live = live, .live_s = live_seconds, .watchdog_s = watchdog_s};
      if (seek_s >= 0.0) run.seek_s = seek_s;
      terrascope::app::start_scripted_run(window, run);
    }
    bool ok = true;
    if (live) {
      terrascope::ui::RobotConnectionOptions o;
      o.simulated = connect_option->count() == 0;
      if (!o.simulated) o.host = connect_host;
      o.profile = profile;
      o.key_file = key;
      ok = window.connect_robot(o);
    } else if (input.empty()) {
      window.open_simulator(sim_seconds, options);
    } else {
      ok = window.open_log(QString::fromStdString(input), options);
    }
    if (!ok && !screenshot.empty()) return terrascope::cli::kExitFailed;
    return QApplication::exec();
  });
}
