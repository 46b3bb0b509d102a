// terrascope-sim: the simulated robot. `record` writes a drive as a KITTI-raw-like log (and
// the LiDAR as a pcap); `snapshot` renders what the robot's cameras see at a time; `serve` is
// the robot on the network (docs/robot-link.md), with fault injection; `replay` sends a real
// capture's packets at their recorded timing.

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include "app/program_main.hpp"
#include "core/base/allocator_tuning.hpp"
#include "core/base/error.hpp"
#include "core/base/output_paths.hpp"
#include "core/link/drive_command.hpp"
#include "core/link/link_faults.hpp"
#include "core/link/link_key.hpp"
#include "core/link/robot_profile.hpp"
#include "core/link/udp_socket.hpp"
#include "core/logs/kitti_raw_writer.hpp"
#include "core/logs/pcap_reader.hpp"
#include "core/logs/pcap_writer.hpp"
#include "core/logs/replay_timing.hpp"
#include "core/sensors/velodyne_packet.hpp"
#include "sim/route.hpp"
#include "sim/sim_camera.hpp"
#include "sim/sim_rig.hpp"
#include "sim/sim_robot.hpp"
#include "sim/sim_source.hpp"
#include "sim/vehicle.hpp"
#include "sim/world.hpp"

namespace {

int run_snapshot(double t_s, const std::string& out_dir, std::uint64_t seed, bool force) {
  using Clock = std::chrono::steady_clock;
  // The folder first (core/base/output_paths.hpp): a file in its place, a folder one may not
  // write or one that holds something (unless --force) ends the run before the world is built.
  const auto rig = terrascope::sim::make_sim_rig();
  std::vector<std::string> outputs;
  for (const auto& cam : rig.cameras) outputs.push_back(cam.name + ".png");
  terrascope::prepare_output_folder(out_dir, {}, force, outputs);
  const auto t0 = Clock::now();
  terrascope::sim::World world(terrascope::sim::WorldConfig{.seed = seed});
  const auto t1 = Clock::now();
  std::printf("world: %zu triangles, %zu buildings, %zu trees, %zu cars, %zu poles (built in %.0f ms)\n",
              world.triangle_count(), world.layout().buildings.size(), world.layout().trees.size(),
              world.layout().cars.size(), world.layout().poles.size(),
              std::chrono::duration<double, std::milli>(t1 - t0).count());
  terrascope::sim::Vehicle vehicle(world.config(), terrascope::sim::Route(world.layout().route_waypoints, 8.0), {}, 0);
  const auto t_ns = static_cast<std::int64_t>(t_s * 1e9);
  vehicle.advance_to(t_ns);
  const Eigen::Isometry3d T_world_lidar = vehicle.T_world_imu(t_ns) * rig.T_imu_lidar;
  for (const auto& cam : rig.cameras) {
    const auto r0 = Clock::now();
    const cv::Mat image = terrascope::sim::render_camera(world, cam, T_world_lidar);
    const auto r1 = Clock::now();
    const std::string path = out_dir + "/" + cam.name + ".png";
    if (!cv::imwrite(path, image)) throw terrascope::IoError(path + ": cannot write");
    std::printf("%s: %dx%d rendered in %.0f ms -> %s\n", cam.name.c_str(), image.cols, image.rows,
                std::chrono::duration<double, std::milli>(r1 - r0).count(), path.c_str());
  }
  return 0;
}

// One position packet per sweep on port 8308, as a GPS-synchronised HDL-32E sends them: a
// $GPRMC of the navigation sample nearest the sweep's time.
void write_position_packet(terrascope::PcapWriter& pcap, const terrascope::SensorBatch& batch, double speed_mps) {
  if (batch.nav.empty()) return;
  const auto nearest = std::min_element(batch.nav.begin(), batch.nav.end(), [&](const auto& a, const auto& b) {
    return std::llabs(a.stamp_ns - batch.stamp_ns) < std::llabs(b.stamp_ns - batch.stamp_ns);
  });
  terrascope::RmcFix fix;
  fix.utc_ns = nearest->stamp_ns;
  fix.valid = true;
  fix.lat_deg = nearest->lat_deg;
  fix.lon_deg = nearest->lon_deg;
  fix.speed_mps = speed_mps;
  // Course over ground: clockwise from north, in [0, 360) at the sentence's 0.1° resolution.
  const double course = std::round((450.0 - nearest->yaw_rad * 180.0 / 3.14159265358979323846) * 10.0) / 10.0;
  fix.course_deg = std::fmod(course, 360.0);
  constexpr std::int64_t kHourNs = 3'600'000'000'000;
  const auto us = static_cast<std::uint32_t>((nearest->stamp_ns % kHourNs) / 1000);
  pcap.write_udp(nearest->stamp_ns, 8308, 8308, terrascope::encode_position_packet(fix, us));
}

struct RecordArgs {
  double seconds = 20.0;
  std::string out_dir;
  std::string pcap_path;
  double camera_rate_hz = terrascope::sim::SimConfig{}.camera_rate_hz;
  bool cameras = true;
  std::uint64_t seed = 1;
  double glitches_per_min = 0.0;
};

int run_record(const RecordArgs& args) {
  using Clock = std::chrono::steady_clock;
  terrascope::sim::SimConfig config;
  config.duration_s = args.seconds;
  config.world.seed = args.seed;
  config.nav.seed = args.seed;
  config.render_cameras = args.cameras;
  config.camera_rate_hz = args.camera_rate_hz;
  config.nav.jumps_per_min = config.nav.dropouts_per_min = config.nav.spikes_per_min = args.glitches_per_min / 3.0;
  // The pcap's path is checked before the drive is built (the log's folder by the writer).
  const std::vector<std::filesystem::path> no_inputs;
  if (!args.pcap_path.empty()) terrascope::check_output_file(args.pcap_path, no_inputs);
  const auto t0 = Clock::now();
  terrascope::sim::SimSource sim(config);
  terrascope::KittiRawWriter writer(args.out_dir, *sim.rig());
  std::optional<terrascope::PcapWriter> pcap;
  if (!args.pcap_path.empty()) pcap.emplace(args.pcap_path);
  const auto t1 = Clock::now();
  std::int64_t last_nav_ns = INT64_MIN;
  std::size_t packets = 0;
  for (std::size_t i = 0; i < sim.size(); ++i) {
    const terrascope::SensorBatch batch = sim.read(i);
    const auto& labels = sim.truth().labels;
    writer.write_sweep(batch.lidar, std::vector<std::uint32_t>(labels.begin(), labels.end()));
    for (const auto& image : batch.images) writer.write_image(image);
    for (const auto& nav : batch.nav) {
      if (nav.stamp_ns <= last_nav_ns) continue;  // batches overlap by a sample on each side
      writer.write_nav(nav);
      last_nav_ns = nav.stamp_ns;
    }
    if (pcap) {
      for (const auto& p : sim.packets()) pcap->write_udp(p.stamp_ns, 2368, 2368, p.payload);
      write_position_packet(*pcap, batch, sim.vehicle().speed_mps());
    }
    packets += sim.packets().size();
    if (i % 50 == 49) std::printf("  %.1f s simulated\n", static_cast<double>(i + 1) / 10.0);
  }
  if (pcap) pcap->close();
  const double wall = std::chrono::duration<double>(Clock::now() - t1).count();
  std::printf(
      "recorded %.1f s to %s in %.1f s (%.2fx real time; world built in %.1f s): %zu sweeps, %zu packets, "
      "%zu images, %zu oxts records\n",
      args.seconds, args.out_dir.c_str(), wall, args.seconds / wall, std::chrono::duration<double>(t1 - t0).count(),
      writer.sweeps(), packets, writer.images(), writer.nav_records());
  if (pcap) std::printf("wrote %zu packets to %s\n", pcap->datagrams_written(), args.pcap_path.c_str());
  return 0;
}

struct ServeArgs {
  double seconds = 3600.0;
  std::string operator_host = "127.0.0.1";
  std::string listen_host = "127.0.0.1";
  std::string key_path = "terrascope-sim.key";
  std::string profile_path;
  std::string drive = "commands";
  double camera_rate_hz = terrascope::sim::SimConfig{}.camera_rate_hz;
  std::uint64_t seed = 1;
  terrascope::LinkPorts ports;
  double loss = 0.0, reorder = 0.0, duplicate = 0.0, delay_ms = 0.0;
  double outage_at_s = -1.0, outage_s = 0.0, restart_at_s = -1.0;
};

std::atomic<terrascope::sim::SimRobot*> g_serving{nullptr};

int run_serve(const ServeArgs& args) {
  namespace sim = terrascope::sim;
  sim::SimRobotConfig config;
  config.sim.duration_s = args.seconds;
  config.sim.world.seed = args.seed;
  config.sim.nav.seed = args.seed;
  config.sim.camera_rate_hz = args.camera_rate_hz;
  config.sim.render_cameras = args.camera_rate_hz > 0.0;
  config.drive = args.drive == "route" ? sim::DriveMode::kRoute : sim::DriveMode::kCommands;
  config.operator_host = args.operator_host;
  config.listen_host = args.listen_host;
  config.ports = args.ports;
  // The key: the file's, or a new one written there (mode 0600) for the operator station to read.
  const std::filesystem::path key_path(args.key_path);
  if (std::filesystem::exists(key_path)) {
    config.link_key = terrascope::read_link_key(key_path);
  } else {
    config.link_key = terrascope::make_link_key();
    terrascope::write_link_key(key_path, config.link_key);
    std::printf("wrote a new link key to %s\n", key_path.c_str());
  }
  // The robot's epoch rises across restarts: kept beside the key.
  config.state_file = key_path.string() + ".epoch";
  config.faults.loss = args.loss;
  config.faults.reorder = args.reorder;
  config.faults.duplicate = args.duplicate;
  config.faults.delay_ns = static_cast<std::int64_t>(args.delay_ms * 1e6);
  if (args.outage_at_s >= 0.0) {
    config.faults.outage_start_ns = static_cast<std::int64_t>(args.outage_at_s * 1e9);
    config.faults.outage_ns = static_cast<std::int64_t>(args.outage_s * 1e9);
  }
  config.faults.seed = args.seed;
  config.restart_at_ns = args.restart_at_s >= 0.0 ? static_cast<std::int64_t>(args.restart_at_s * 1e9) : -1;
  sim::SimRobot robot(config);
  if (!args.profile_path.empty()) {
    terrascope::RobotProfile local = robot.profile();  // the operator's copy names the key file
    local.key_file = std::filesystem::absolute(key_path);
    terrascope::write_robot_profile(local, args.profile_path);
    std::printf("wrote the robot profile to %s\n", args.profile_path.c_str());
  }
  std::printf(
      "serving on %s (stream tcp %u, commands udp %u) to %s (lidar %u, position %u, navigation %u); "
      "driving by %s\n",
      args.listen_host.c_str(), args.ports.stream, args.ports.command, args.operator_host.c_str(), args.ports.lidar,
      args.ports.position, args.ports.nav, args.drive.c_str());
  std::fflush(stdout);
  g_serving.store(&robot);
  std::signal(SIGINT, [](int) {
    if (auto* r = g_serving.load()) r->stop();
  });
  std::signal(SIGTERM, [](int) {
    if (auto* r = g_serving.load()) r->stop();
  });
  std::atomic<bool> done{false};
  std::thread progress([&] {
    for (int tick = 1; !done.load(); ++tick) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (tick % 50 != 0) continue;
      const sim::SimRobotStats s = robot.stats();
      std::printf(
          "  %.1f s served: %zu packets, %zu navigation, %zu camera frames; %zu stream clients; commands "
          "%zu accepted, %zu refused; %.1f m/s; late by at most %.0f ms\n",
          static_cast<double>(s.batches) / 10.0, s.packets, s.nav_datagrams, s.camera_frames, s.stream_clients,
          s.commands.accepted,
          s.commands.malformed + s.commands.forged + s.commands.replayed + s.commands.out_of_order + s.commands.stale,
          s.speed_mps, s.late_ms_max);
      std::fflush(stdout);
    }
  });
  // However the drive ends, the progress thread is joined (a robot error then reaches main).
  struct JoinProgress {
    std::atomic<bool>& done;
    std::thread& progress;
    ~JoinProgress() {
      g_serving.store(nullptr);
      done.store(true);
      progress.join();
    }
  };
  {
    const JoinProgress join{done, progress};
    robot.run();
  }
  const sim::SimRobotStats s = robot.stats();
  std::printf(
      "served %.1f s: %zu batches, %zu packets, %zu position packets, %zu navigation datagrams, %zu camera "
      "frames, %zu restarts\n"
      "faults: %zu offered, %zu sent, %zu lost, %zu reordered, %zu duplicated, %zu in the outage\n"
      "commands: %zu accepted, %zu malformed, %zu forged, %zu replayed, %zu out of order, %zu stale; "
      "%zu dead-man stops (last %.0f ms after the last valid command)\n",
      static_cast<double>(s.batches) / 10.0, s.batches, s.packets, s.position_packets, s.nav_datagrams, s.camera_frames,
      s.restarts, s.faults.offered, s.faults.sent, s.faults.lost, s.faults.reordered, s.faults.duplicated,
      s.faults.in_outage, s.commands.accepted, s.commands.malformed, s.commands.forged, s.commands.replayed,
      s.commands.out_of_order, s.commands.stale, s.dead_man_stops, s.last_stop_delay_ms);
  return 0;
}

struct ReplayArgs {
  std::string capture;
  std::string operator_host = "127.0.0.1";
  std::uint16_t lidar_port = 2368, position_port = 8308;
  double speed = 1.0;
  double loss = 0.0, reorder = 0.0, duplicate = 0.0;
  std::uint64_t seed = 1;
};

// Sends a capture's Velodyne packets (data and position) at their recorded timing, as
// Velodyne's own tools replay a pcap: a real sensor's stream for the operator station.
int run_replay(const ReplayArgs& args) {
  using Steady = std::chrono::steady_clock;
  terrascope::PcapReader reader(args.capture);
  terrascope::UdpSocket sender;
  terrascope::LinkFaultConfig fc{
      .loss = args.loss, .reorder = args.reorder, .duplicate = args.duplicate, .seed = args.seed};
  terrascope::LinkFaults data_faults(fc), position_faults(fc);
  terrascope::ReplayTiming timing(args.speed);
  const Steady::time_point start = Steady::now();
  std::size_t sent = 0, data = 0, position = 0;
  double late_ms_max = 0.0;
  while (const std::optional<terrascope::UdpDatagram> d = reader.next()) {
    const std::size_t jumps_before = timing.jumps();
    const std::int64_t due_ns = timing.due_ns(d->capture_ns);
    if (timing.jumps() > jumps_before && timing.jumps() <= 5) {
      std::fprintf(stderr, "replay: packet %zu's stamp jumps %+.3f s from the one before: sent right after it%s\n",
                   data + position + 1, static_cast<double>(timing.last_jump_ns()) * 1e-9,
                   timing.jumps() == 5 ? " (further jumps are only counted)" : "");
    }
    const std::int64_t t = static_cast<std::int64_t>(static_cast<double>(due_ns) * args.speed);  // capture time, for the faults
    const auto due = start + std::chrono::nanoseconds(due_ns);
    const auto now = Steady::now();
    if (due > now) {
      std::this_thread::sleep_until(due);
    } else {
      late_ms_max = std::max(late_ms_max, std::chrono::duration<double, std::milli>(now - due).count());
    }
    const bool is_data = d->dst_port == terrascope::velodyne::kDataPort;
    const terrascope::Endpoint to{args.operator_host, is_data ? args.lidar_port : args.position_port};
    for (const auto& out : (is_data ? data_faults : position_faults).offer(d->payload, t)) {
      if (sender.send_to(to, out)) ++sent;
    }
    ++(is_data ? data : position);
  }
  std::printf(
      "replayed %s: %zu data and %zu position packets over %.1f s (%.2fx), %zu datagrams sent; late by at "
      "most %.0f ms; %zu stamp jumps over %.0f s taken out; faults: %zu lost, %zu reordered, %zu duplicated\n",
      args.capture.c_str(), data, position, std::chrono::duration<double>(Steady::now() - start).count(), args.speed,
      sent, late_ms_max, timing.jumps(), static_cast<double>(terrascope::ReplayTiming::kDefaultMaxGapNs) * 1e-9,
      data_faults.counts().lost + position_faults.counts().lost,
      data_faults.counts().reordered + position_faults.counts().reordered,
      data_faults.counts().duplicated + position_faults.counts().duplicated);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  terrascope::configure_allocator_for_streaming();
  CLI::App app{"Terrascope simulated robot", "terrascope-sim"};
  app.option_defaults()->always_capture_default();  // every option's help shows its default
  app.require_subcommand(1);
  double t_s = 10.0;
  std::string out_dir = "snapshot";
  std::uint64_t seed = 1;
  CLI::App* snapshot = app.add_subcommand("snapshot", "Render the cameras at time T on the default route");
  snapshot->add_option("--time", t_s, "Seconds into the drive");
  snapshot->add_option("--out", out_dir, "Output folder (one PNG per camera)");
  bool snapshot_force = false;
  snapshot->add_flag("--force", snapshot_force,
                     "Write into an --out folder that holds files: the camera PNGs are replaced, the rest kept");
  snapshot->add_option("--seed", seed, "World seed");
  RecordArgs rec;
  CLI::App* record = app.add_subcommand("record", "Drive the default route and write it as a KITTI-raw-like log");
  record->add_option("--seconds", rec.seconds, "Length of the drive in seconds")->check(CLI::PositiveNumber);
  record->add_option("--out", rec.out_dir, "Output folder (the log)")->required();
  record->add_option("--pcap", rec.pcap_path, "Also write the LiDAR's UDP packets as a pcap file");
  record->add_option("--camera-rate", rec.camera_rate_hz, "Frames per second (Hz) of each camera (0: no images)")
      ->check(CLI::NonNegativeNumber);
  record->add_option("--seed", rec.seed, "World and noise seed");
  record
      ->add_option("--nav-glitches", rec.glitches_per_min,
                   "GPS/IMU glitches per minute (jumps, dropouts and attitude spikes in equal parts)")
      ->check(CLI::NonNegativeNumber);
  ServeArgs serve_args;
  CLI::App* serve = app.add_subcommand("serve", "Be a robot on the network: stream the sensors, drive by commands");
  serve->add_option("--seconds", serve_args.seconds, "Length of the drive in seconds")->check(CLI::PositiveNumber);
  serve->add_option("--to", serve_args.operator_host, "Where the UDP streams go (the operator station)");
  serve->add_option("--listen", serve_args.listen_host, "Address the stream and the command port listen on");
  serve->add_option("--key", serve_args.key_path, "Link key file (made with a new key, mode 0600, when absent; FILE.epoch keeps the robot's session number)");
  serve->add_option("--profile-out", serve_args.profile_path, "Also write the robot profile (TOML) here");
  serve->add_option("--drive", serve_args.drive, "route: follow the route; commands: drive by the operator (default)")
      ->check(CLI::IsMember({"route", "commands"}));
  serve->add_option("--camera-rate", serve_args.camera_rate_hz, "Frames per second (Hz) of each camera (0: none)")
      ->check(CLI::NonNegativeNumber);
  serve->add_option("--seed", serve_args.seed, "World, noise and fault seed");
  serve->add_option("--lidar-port", serve_args.ports.lidar, "Velodyne data packets (UDP)");
  serve->add_option("--position-port", serve_args.ports.position, "Velodyne position packets (UDP)");
  serve->add_option("--nav-port", serve_args.ports.nav, "Navigation datagrams (UDP)");
  serve->add_option("--stream-port", serve_args.ports.stream, "Profile and camera frames (TCP, listening)");
  serve->add_option("--command-port", serve_args.ports.command, "Drive commands (UDP, listening)");
  serve->add_option("--loss", serve_args.loss, "Fault: fraction of datagrams lost (0–0.3)")
      ->check(CLI::Range(0.0, 0.3));
  serve->add_option("--reorder", serve_args.reorder, "Fault: fraction of datagrams sent after the next")
      ->check(CLI::Range(0.0, 1.0));
  serve->add_option("--duplicate", serve_args.duplicate, "Fault: fraction of datagrams sent twice")
      ->check(CLI::Range(0.0, 1.0));
  serve->add_option("--delay-ms", serve_args.delay_ms, "Fault: everything leaves this many milliseconds later")
      ->check(CLI::NonNegativeNumber);
  serve->add_option("--outage-at", serve_args.outage_at_s, "Fault: the link goes down at this drive time (s; -1: never)")
      ->check(CLI::NonNegativeNumber);
  serve->add_option("--outage", serve_args.outage_s, "Fault: the outage lasts this many seconds")->check(CLI::NonNegativeNumber);
  serve
      ->add_option("--restart-at", serve_args.restart_at_s,
                   "Fault: the robot restarts at this drive time (s; -1: never; its software down 1.5 s, counters from 0)")
      ->check(CLI::NonNegativeNumber);
  std::string key_out;
  CLI::App* key = app.add_subcommand("key", "Make a new link key for a robot and its operator stations (mode 0600)");
  key->add_option("file", key_out, "The key file to create (never overwritten)")->required();
  ReplayArgs replay_args;
  CLI::App* replay = app.add_subcommand("replay", "Send a Velodyne capture's packets at their recorded timing");
  replay->add_option("capture", replay_args.capture, "The capture (.pcap / .pcapng)")->required();
  replay->add_option("--to", replay_args.operator_host, "Where the packets go (the operator station)");
  replay->add_option("--lidar-port", replay_args.lidar_port, "Data packets (UDP)");
  replay->add_option("--position-port", replay_args.position_port, "Position packets (UDP)");
  replay->add_option("--speed", replay_args.speed, "Times the recorded timing: 2 sends twice as fast (0.1 to 100)")->check(CLI::Range(0.1, 100.0));
  replay->add_option("--loss", replay_args.loss, "Fault: fraction of datagrams lost (0–0.3)")
      ->check(CLI::Range(0.0, 0.3));
  replay->add_option("--reorder", replay_args.reorder, "Fault: fraction sent after the next")
      ->check(CLI::Range(0.0, 1.0));
  replay->add_option("--duplicate", replay_args.duplicate, "Fault: fraction sent twice")->check(CLI::Range(0.0, 1.0));
  replay->add_option("--seed", replay_args.seed, "Fault seed");
  if (const auto code = terrascope::cli::parse_command_line(app, argc, argv)) return *code;
  rec.cameras = rec.camera_rate_hz > 0.0;
  return terrascope::cli::run_reporting([&] {
    if (app.got_subcommand(record)) return run_record(rec);
    if (app.got_subcommand(snapshot)) return run_snapshot(t_s, out_dir, seed, snapshot_force);
    if (app.got_subcommand(serve)) return run_serve(serve_args);
    if (app.got_subcommand(replay)) return run_replay(replay_args);
    if (app.got_subcommand(key)) {
      terrascope::write_link_key(key_out, terrascope::make_link_key());
      std::printf("wrote a new link key to %s\n", key_out.c_str());
    }
    return terrascope::cli::kExitOk;
  });
}
