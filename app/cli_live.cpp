#include "app/cli_live.hpp"

#include <cstdio>
#include <filesystem>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "app/cli_output.hpp"
#include "core/base/output_paths.hpp"
#include "core/link/live_source.hpp"
#include "core/link/link_key.hpp"
#include "core/link/robot_link.hpp"

namespace terrascope::cli {
namespace {

// What the link refused as not the robot's, and whether what it took was authenticated.
std::string trust_line(const LinkTrust& t) {
  char line[512];
  std::snprintf(line, sizeof line,
                "trust: robot %s%s; refused %zu forged, %zu replayed, %zu too far ahead, %zu before the session, "
                "%zu from other senders, %zu stale; %zu failed handshakes, %zu forged frames; %zu images over budget; "
                "%zu thread faults caught",
                t.robot.empty() ? "not authenticated" : ("\"" + t.robot + "\" authenticated").c_str(),
                t.unauthenticated_sensor ? ", LiDAR an unauthenticated sensor" : "", t.forged, t.replayed,
                t.too_far_ahead, t.before_session, t.foreign_sender, t.stale, t.handshakes_failed, t.frames_forged,
                t.images_dropped, t.thread_faults);
  return line;
}

nlohmann::json trust_json(const LinkTrust& t) {
  return {{"authenticated", t.authenticated}, {"unauthenticated_sensor", t.unauthenticated_sensor},
          {"robot", t.robot},               {"robot_epoch", t.robot_epoch},
          {"forged", t.forged},             {"replayed", t.replayed},
          {"too_far_ahead", t.too_far_ahead}, {"before_session", t.before_session},
          {"foreign_sender", t.foreign_sender}, {"stale", t.stale},
          {"handshakes_failed", t.handshakes_failed}, {"frames_forged", t.frames_forged},
          {"images_dropped", t.images_dropped}, {"thread_faults", t.thread_faults}};
}

std::string stream_line(const char* name, const StreamHealth& s) {
  char line[256];
  std::snprintf(line, sizeof line, "%-10s %8zu received, %6zu lost (%.2f %%), %6zu refused, %7.1f /s, latency %.1f ms",
                name, s.received, s.lost, 100.0 * s.loss_fraction(), s.rejected, s.rate_hz, s.latency_ms);
  return line;
}

nlohmann::json stream_json(const StreamHealth& s) {
  return {{"received", s.received}, {"bytes", s.bytes},     {"lost", s.lost},
          {"refused", s.rejected},  {"rate_hz", s.rate_hz}, {"latency_ms", std::isfinite(s.latency_ms) ? s.latency_ms : -1.0}};
}

}  // namespace

CLI::App* add_live_command(CLI::App& app, LiveArgs& args) {
  CLI::App* cmd = app.add_subcommand("live", "Connect to a robot (or terrascope-sim serve) and map its link live");
  cmd->add_option("--connect", args.host, "The robot's address (its stream; the UDP streams come to this machine)")
      ->required();
  cmd->add_option("--seconds", args.seconds, "Map this many seconds of data, then stop (default: until quiet)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--idle-end", args.idle_end_s, "Stop when no batch came for this long (s; 0: never)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--wait", args.first_batch_timeout_s, "Give up when no batch came within this long (s)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--profile", args.profile_path, "The robot profile (TOML); otherwise the one the robot sends");
  cmd->add_option("--key", args.key_path, "The robot's link key file (mode 0600); otherwise the profile's key_file");
  cmd->add_option("--record", args.record_dir,
                  "Record everything received into this folder (profile.toml, link.pcap, stream.bin), "
                  "which `build` and the application open as a log");
  cmd->add_option("--listen", args.listen_host,
                  "Address the UDP streams are received on (default: the local address that faces the robot)");
  cmd->add_option("--lidar-port", args.ports.lidar, "Velodyne data packets (UDP)");
  cmd->add_option("--position-port", args.ports.position, "Velodyne position packets (UDP)");
  cmd->add_option("--nav-port", args.ports.nav, "Navigation datagrams (UDP)");
  cmd->add_option("--stream-port", args.ports.stream, "The robot's stream (TCP)");
  add_terrain_options(*cmd, args.build);
  return cmd;
}

int run_live(const LiveArgs& args) {
  RobotLinkConfig config;
  config.robot_host = args.host;
  config.listen_host = args.listen_host;
  config.ports = args.ports;
  if (!args.profile_path.empty()) {
    config.profile = read_robot_profile(args.profile_path);
    config.ports = args.ports;  // the command line's ports, which default to the standard ones
  }
  std::filesystem::path key_file = args.key_path;
  if (key_file.empty() && config.profile) key_file = config.profile->key_file;
  if (!key_file.empty()) config.link_key = read_link_key(key_file);
  // Every output can be written, before the link opens.
  check_build_outputs(args.build, {});
  if (!args.record_dir.empty()) prepare_output_folder(args.record_dir, {}, false, {});
  RobotLink link(config);
  std::shared_ptr<LinkRecorder> recorder;
  if (!args.record_dir.empty()) {
    recorder = std::make_shared<LinkRecorder>(args.record_dir, config.profile);
    link.record_to(recorder);
  }
  LiveSourceOptions options;
  options.max_data_ns = static_cast<std::int64_t>(args.seconds * 1e9);
  options.idle_end = std::chrono::milliseconds(static_cast<std::int64_t>(args.idle_end_s * 1000));
  options.first_batch_timeout = std::chrono::milliseconds(static_cast<std::int64_t>(args.first_batch_timeout_s * 1000));
  LiveSource source(link, options);
  std::printf("live: connecting to %s (stream tcp %u), receiving on %s (lidar %u, position %u, navigation %u)\n",
              args.host.c_str(), args.ports.stream, link.config().listen_host.c_str(), args.ports.lidar, args.ports.position,
              args.ports.nav);
  std::fflush(stdout);
  const int rc = build_from_source(source, args.build, SourceMode::kLive, [&](const BatchReport& report) {
    if (args.build.quiet || report.index % 50 != 49) return;
    const LinkHealth h = link.health();
    std::printf("link: lidar %.0f/s lost %zu, nav %.0f/s lost %zu, cameras %.1f/s, stream %s, batches dropped %zu\n",
                h.lidar.rate_hz, h.lidar.lost, h.nav.rate_hz, h.nav.lost, h.camera.rate_hz,
                h.stream_connected ? "up" : "down", h.batches_dropped);
    std::fflush(stdout);
  });
  link.stop();
  if (recorder) {
    link.record_to(nullptr);
    recorder->close();
    std::printf("recorded %zu datagrams and %zu stream frames to %s\n", recorder->datagrams(), recorder->frames(),
                args.record_dir.c_str());
  }
  const LinkHealth h = link.health();
  std::printf("link summary (%s):\n  %s\n  %s\n  %s\n  %s\n", args.host.c_str(), stream_line("lidar", h.lidar).c_str(),
              stream_line("position", h.position).c_str(), stream_line("nav", h.nav).c_str(),
              stream_line("cameras", h.camera).c_str());
  std::printf("  stream connections %zu, profile %s; batches %zu handed on, %zu dropped by the link; %zu datagrams "
              "dropped; %zu images late (%zu too old); %zu sweeps without a profile; %zu batches out of time order\n",
              h.stream_connects, h.profile_received ? "received" : "missing", h.batches, h.batches_dropped,
              h.datagrams_dropped, h.images_late, h.images_too_old, h.sweeps_without_profile, source.batches_out_of_order());
  std::printf("  %s\n", trust_line(h.trust).c_str());
  if (!h.last_error.empty()) std::printf("  last link error: %s\n", h.last_error.c_str());
  if (const auto status = link.robot_status()) {
    const RobotStatus& r = status->first;
    std::printf("  robot: commands %llu accepted, %llu refused; %u dead-man stops; %.1f m/s\n",
                static_cast<unsigned long long>(r.accepted), static_cast<unsigned long long>(r.refused()),
                r.dead_man_stops, static_cast<double>(r.speed_mps));
  }
  if (!args.build.out_dir.empty()) {
    const nlohmann::json j = {{"lidar", stream_json(h.lidar)},
                              {"position", stream_json(h.position)},
                              {"nav", stream_json(h.nav)},
                              {"camera", stream_json(h.camera)},
                              {"stream_connects", h.stream_connects},
                              {"batches", h.batches},
                              {"batches_dropped", h.batches_dropped},
                              {"datagrams_dropped", h.datagrams_dropped},
                              {"images_late", h.images_late},
                              {"images_too_old", h.images_too_old},
                              {"images_over_budget", h.images_over_budget},
                              {"trust", trust_json(h.trust)}};
    write_text_file(std::filesystem::path(args.build.out_dir) / "link.json", j.dump(2) + "\n");
  }
  return rc;
}

}  // namespace terrascope::cli
