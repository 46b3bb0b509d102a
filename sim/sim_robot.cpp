#include "sim/sim_robot.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <functional>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "core/base/timestamp.hpp"
#include "core/link/datagram_seal.hpp"
#include "core/link/link_epoch.hpp"
#include "core/link/nav_datagram.hpp"
#include "core/link/stream_session.hpp"
#include "core/sensors/nmea.hpp"
#include "core/link/robot_stream.hpp"
#include "sim/sim_rig.hpp"
#include "core/link/tcp_socket.hpp"
#include "core/link/udp_socket.hpp"
#include "core/sensors/velodyne_packet.hpp"

namespace terrascope::sim {
namespace {

using Steady = std::chrono::steady_clock;
constexpr std::int64_t kRestartPauseNs = 1'500'000'000;

// The position packet of a navigation sample, as a GPS-synchronised HDL-32E sends it: $GPRMC
// with the course over ground (clockwise from north, at the sentence's 0.1°).
std::array<std::byte, velodyne::kPositionPacketBytes> position_packet_of(const NavSample& nav, double speed_mps) {
  RmcFix fix;
  fix.utc_ns = nav.stamp_ns;
  fix.valid = true;
  fix.lat_deg = nav.lat_deg;
  fix.lon_deg = nav.lon_deg;
  fix.speed_mps = speed_mps;
  const double course = std::round((450.0 - nav.yaw_rad * 180.0 / std::numbers::pi) * 10.0) / 10.0;
  fix.course_deg = std::fmod(course, 360.0);
  constexpr std::int64_t kHourNs = 3'600'000'000'000;
  const auto us = static_cast<std::uint32_t>((nav.stamp_ns % kHourNs) / 1000);
  return encode_position_packet(fix, us);
}

// Each UDP stream has its own faults (reordering happens within a stream), seeded apart.
LinkFaults faults_for(const LinkFaultConfig& faults, std::uint64_t index) {
  LinkFaultConfig f = faults;
  f.seed = faults.seed * 4 + index;
  return LinkFaults(f);
}

// A restart at `restart_at` (drive time; < 0: none) keeps the robot down at drive time `t`.
bool restarting(std::int64_t restart_at, std::int64_t t) {
  return restart_at >= 0 && t >= restart_at && t < restart_at + kRestartPauseNs;
}

// One thing a batch sends.
struct Item {
  std::int64_t stamp_ns;
  int kind;  // 0 packet, 1 nav, 2 position, 3 camera
  std::size_t index;
};

// Everything the batch sends, in time order: its LiDAR packets, its navigation samples newer
// than `last_nav_ns`, a position packet (when it has navigation) and its images.
std::vector<Item> items_in_time_order(const std::vector<SimPacket>& packets, const SensorBatch& batch,
                                      std::int64_t last_nav_ns) {
  std::vector<Item> items;
  for (std::size_t k = 0; k < packets.size(); ++k) items.push_back({packets[k].stamp_ns, 0, k});
  for (std::size_t k = 0; k < batch.nav.size(); ++k) {
    if (batch.nav[k].stamp_ns > last_nav_ns) items.push_back({batch.nav[k].stamp_ns, 1, k});
  }
  if (!batch.nav.empty()) items.push_back({batch.stamp_ns, 2, 0});
  for (std::size_t k = 0; k < batch.images.size(); ++k) items.push_back({batch.images[k].stamp_ns, 3, k});
  std::stable_sort(items.begin(), items.end(), [](const Item& a, const Item& b) { return a.stamp_ns < b.stamp_ns; });
  return items;
}

CameraFrame camera_frame_of(const CameraImage& image, std::uint32_t sequence, int jpeg_quality) {
  std::vector<std::uint8_t> jpeg;
  cv::imencode(".jpg", image.bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, jpeg_quality});
  CameraFrame f;
  f.camera_index = image.camera_index;
  f.sequence = sequence;
  f.stamp_ns = image.stamp_ns;
  f.jpeg.resize(jpeg.size());
  std::memcpy(f.jpeg.data(), jpeg.data(), jpeg.size());
  return f;
}

// A connection to the stream that has not completed the handshake yet.
struct PendingClient {
  std::unique_ptr<TcpConnection> connection;
  RobotStreamReader reader{RobotStreamReader::Mode::kLink};
  RobotHandshake handshake;
  Steady::time_point deadline;
  PendingClient(std::unique_ptr<TcpConnection> c, const LinkKeys& keys, std::uint64_t epoch)
      : connection(std::move(c)), handshake(keys, epoch), deadline(Steady::now() + std::chrono::seconds(2)) {}
};

struct StreamClient {
  std::unique_ptr<TcpConnection> connection;
  StreamSealer sealer;
};

constexpr std::size_t kMaxPendingClients = 32;

}  // namespace

struct SimRobot::Impl {
  SimRobotConfig config;
  LinkKeys keys;
  UdpSocket sender;
  UdpSocket commands;
  std::unique_ptr<TcpListener> listener;
  std::atomic<bool> stop{false};
  std::atomic<bool> link_down{false};  // a restart or an outage: no stream connection
  mutable std::mutex mutex;            // guards what follows
  std::condition_variable wake;
  std::deque<std::pair<StreamFrameType, std::vector<std::byte>>> frames;  // for the stream client
  std::uint64_t epoch;
  CommandGate gate;
  std::int64_t last_accept_ns = 0;
  SimRobotStats stats;
  RobotProfile profile;
  std::array<std::uint64_t, 3> counters{};  // of the sealed UDP streams: LiDAR, position, navigation

  explicit Impl(SimRobotConfig c)
      : config(std::move(c)),
        keys(config.link_key, config.robot_name),
        commands(Endpoint{config.listen_host, config.ports.command}),
        listener(std::make_unique<TcpListener>(Endpoint{config.listen_host, config.ports.stream})),
        epoch(new_epoch()),
        gate(keys.operator_to_robot, epoch, [this] { return config.clock(); }) {
    stats.epoch = epoch;
  }

  std::uint64_t new_epoch() {
    if (config.state_file.empty()) return link_epoch_from_clock(config.clock);
    const LinkEpoch e = next_link_epoch(config.state_file, config.clock);
    if (!e.warning.empty()) std::fprintf(stderr, "terrascope-sim: %s\n", e.warning.c_str());
    return e.epoch;
  }

  void serve_commands() {
    std::array<std::byte, 256> buffer{};
    while (!stop.load()) {
      const auto n = commands.receive(buffer, std::chrono::milliseconds(50));
      if (!n) continue;
      const std::lock_guard lock(mutex);
      if (gate.accept(std::span(buffer).first(*n)) == CommandVerdict::kAccepted) last_accept_ns = config.clock();
    }
  }

  // One operator at a time: the latest to complete the handshake. Connections that do not
  // complete it within 2 s (or send anything else) are closed; they never hold the stream.
  void serve_stream() {
    std::vector<PendingClient> pending;
    std::optional<StreamClient> client;
    std::vector<std::byte> buffer(4096);
    while (!stop.load()) {
      if (link_down.load()) {
        pending.clear();
        client.reset();
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        continue;
      }
      // Every connection waiting is taken at once (a flood of them must not keep the operator's
      // in the backlog); beyond kMaxPendingClients the oldest go, so the newest — an operator
      // that just connected and sent its hello — is served.
      auto wait = std::chrono::milliseconds(client ? 0 : 10);
      for (int taken = 0; taken < 256; ++taken) {
        std::unique_ptr<TcpConnection> c = listener->accept(wait);
        if (!c) break;
        wait = std::chrono::milliseconds(0);
        if (pending.size() >= kMaxPendingClients) {
          pending.erase(pending.begin());
          refused();
        }
        const std::lock_guard lock(mutex);
        pending.emplace_back(std::move(c), keys, epoch);
      }
      for (std::size_t i = 0; i < pending.size();) {
        std::optional<StreamClient> authenticated;
        const bool keep = advance(pending[i], buffer, authenticated);
        if (authenticated) {
          client = std::move(authenticated);  // replaces the one before: an operator that came back
          start_client(*client);
        }
        if (keep && !authenticated) {
          ++i;
        } else {
          if (!keep) refused();
          pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(i));
        }
      }
      if (client && !send_waiting(*client)) client.reset();
    }
  }

  // A server thread's loop under a handler: an error is reported and counted, and the loop
  // starts again (after 100 ms) until stop() — the robot never ends for what a client sent.
  void guarded(const char* what, const std::function<void()>& loop) {
    while (!stop.load()) {
      try {
        loop();
        return;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "terrascope-sim: %s server: %s (caught; it goes on)\n", what, e.what());
      } catch (...) {
        std::fprintf(stderr, "terrascope-sim: %s server: an exception of unknown type (caught; it goes on)\n", what);
      }
      {
        const std::lock_guard lock(mutex);
        ++stats.thread_faults;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  }

  void refused() {
    const std::lock_guard lock(mutex);
    ++stats.stream_refused;
  }

  // Reads what a pending connection sent, answers its hello; false when it is to be closed
  // (a wrong key, a frame out of place, the peer gone, too slow). `done` when it authenticated.
  bool advance(PendingClient& p, std::span<std::byte> buffer, std::optional<StreamClient>& done) {
    if (Steady::now() > p.deadline) return false;
    try {
      const std::optional<std::size_t> n = p.connection->read(buffer, std::chrono::milliseconds(0));
      if (!n) return false;
      p.reader.feed(buffer.first(*n));
      while (std::optional<StreamFrame> f = p.reader.next()) {
        if (f->type == StreamFrameType::kHello) {
          p.connection->write_all(p.handshake.on_hello(*f), std::chrono::milliseconds(500));
        } else {
          p.handshake.on_auth(*f);  // AuthError or ParseError unless it is the right auth
          done = StreamClient{std::move(p.connection), p.handshake.robot_frames()};
          return true;
        }
      }
      return p.reader.buffered_bytes() <= 4096;  // a handshake is small
    } catch (const Error&) {
      return false;
    }
  }

  void start_client(StreamClient& c) {
    {
      const std::lock_guard lock(mutex);
      ++stats.stream_clients;
      frames.clear();  // a new client starts with the profile and what comes next
    }
    const std::string text = format_robot_profile(profile);
    try {
      c.connection->write_all(c.sealer.seal(StreamFrameType::kProfile, as_bytes_of(text)), std::chrono::seconds(2));
    } catch (const IoError&) {
      c.connection.reset();
    }
  }

  // Sends the frames waiting (up to 10 ms for one); false when the operator went away.
  bool send_waiting(StreamClient& c) {
    if (!c.connection) return false;
    for (;;) {
      std::pair<StreamFrameType, std::vector<std::byte>> frame;
      {
        std::unique_lock lock(mutex);
        wake.wait_for(lock, std::chrono::milliseconds(10), [&] { return stop.load() || !frames.empty(); });
        if (frames.empty()) return true;
        frame = std::move(frames.front());
        frames.pop_front();
      }
      try {
        c.connection->write_all(c.sealer.seal(frame.first, frame.second), std::chrono::seconds(2));
      } catch (const IoError&) {
        return false;  // the operator went away (or stopped reading): wait for the next one
      }
    }
  }

  void queue_frame(StreamFrameType type, std::vector<std::byte> payload) {
    {
      const std::lock_guard lock(mutex);
      frames.emplace_back(type, std::move(payload));
      while (frames.size() > 16) frames.pop_front();  // a slow client loses the oldest frames
    }
    wake.notify_one();
  }

  // Sealed (the robot relays its sensors' packets with its own tag), then the faults.
  void send_udp(SealedStream stream, std::uint16_t port, std::span<const std::byte> datagram, LinkFaults& faults,
                std::int64_t t_ns) {
    std::uint64_t counter = 0;
    std::uint64_t session = 0;
    {
      const std::lock_guard lock(mutex);
      counter = ++counters.at(static_cast<std::size_t>(stream) - 1);
      session = epoch;
    }
    const std::vector<std::byte> sealed = seal_datagram(keys.robot_to_operator, stream, session, counter, datagram);
    for (const auto& d : faults.offer(sealed, t_ns)) sender.send_to(Endpoint{config.operator_host, port}, d);
  }

  // Drives the vehicle by the gate's verdict, and notes dead-man stops.
  void steer(Vehicle& vehicle, bool& driving) {
    const std::lock_guard lock(mutex);
    const std::optional<terrascope::DriveCommand> c = gate.current();
    stats.commands = gate.counts();
    if (c) {
      if (config.drive == DriveMode::kCommands) vehicle.command({c->linear_mps, c->angular_radps});
      driving = true;
      return;
    }
    // No command to drive by: none yet, an emergency stop, or the dead man.
    const bool emergency = gate.emergency_stopped();
    if (driving) {
      driving = false;
      if (!emergency) {
        ++stats.dead_man_stops;
        stats.last_stop_delay_ms = static_cast<double>(config.clock() - last_accept_ns) * 1e-6;
      }
    }
    if (config.drive == DriveMode::kCommands || emergency) vehicle.stop();
  }

  // The state of one run(): the drive, when it started and the sequence numbers it sends.
  struct Drive {
    LinkFaults lidar_faults, nav_faults, position_faults;
    std::int64_t start_ns;
    Steady::time_point start_steady;
    SimSource sim;
    bool driving = false;
    bool restarted = false;
    std::int64_t last_nav_ns = INT64_MIN;
    std::vector<std::uint32_t> camera_sequence;
    std::uint64_t nav_sequence = 0;

    explicit Drive(const SimRobotConfig& config)
        : lidar_faults(faults_for(config.faults, 0)),
          nav_faults(faults_for(config.faults, 1)),
          position_faults(faults_for(config.faults, 2)),
          start_ns(config.clock()),
          start_steady(Steady::now()),
          sim(sim_config(config.sim, start_ns)),
          camera_sequence(sim.rig()->cameras.size(), 0) {
      if (config.drive == DriveMode::kCommands) sim.vehicle().park();
    }
    static SimConfig sim_config(SimConfig sc, std::int64_t start_ns) {
      sc.start_stamp_ns = start_ns;
      sc.nav_lookahead_s = 0.0;  // it drives by commands that have not come yet
      return sc;
    }
  };

  // Batch i of the drive: each thing it sends at its time, twice a second the robot's status.
  void send_batch(Drive& d, std::size_t i) {
    steer(d.sim.vehicle(), d.driving);
    const SensorBatch batch = d.sim.read(i);
    for (const Item& item : items_in_time_order(d.sim.packets(), batch, d.last_nav_ns)) send_item(d, batch, item);
    if (i % 5 == 4 && !link_down.load()) {  // twice a second: what the gate made of the commands
      queue_frame(StreamFrameType::kStatus, encode_status_payload(status(d)));
    }
    const std::lock_guard lock(mutex);
    ++stats.batches;
    stats.packets += d.sim.packets().size();
    stats.faults = d.lidar_faults.counts();
    stats.speed_mps = d.sim.vehicle().speed_mps();
  }

  void send_item(Drive& d, const SensorBatch& batch, const Item& item) {
    const std::int64_t t = item.stamp_ns - d.start_ns;  // stream time
    wait_until(d.start_steady + std::chrono::nanoseconds(t + config.faults.delay_ns));
    if (item.kind == 1) d.last_nav_ns = batch.nav[item.index].stamp_ns;
    // A restart: the robot's software is down for a while (the vehicle drives on), then
    // comes back with its counters from zero and its stream listening anew.
    if (restarting(config.restart_at_ns, t)) {
      restart(d);
      return;
    }
    link_down.store(d.lidar_faults.in_outage(t));
    switch (item.kind) {
      case 0:
        send_udp(SealedStream::kLidar, config.ports.lidar, d.sim.packets()[item.index].payload, d.lidar_faults, t);
        break;
      case 1:
        send_nav(d, batch.nav[item.index], t);
        break;
      case 2:
        send_position(d, batch, t);
        break;
      default:
        send_camera(d, batch.images[item.index], t);
        break;
    }
  }

  // Sleeps until `due`, or notes how late the robot is.
  void wait_until(Steady::time_point due) {
    const auto now = Steady::now();
    if (due > now) {
      std::this_thread::sleep_until(due);
    } else {
      const std::lock_guard lock(mutex);
      stats.late_ms_max = std::max(stats.late_ms_max, std::chrono::duration<double, std::milli>(now - due).count());
    }
  }

  // Down, then up in a new session: a new epoch, counters from 1, a new gate (commands of the
  // old session refused; the vehicle stops until the operator drives it in the new one).
  void restart(Drive& d) {
    link_down.store(true);
    d.nav_sequence = 0;
    std::fill(d.camera_sequence.begin(), d.camera_sequence.end(), 0U);
    if (d.restarted) return;
    d.restarted = true;
    const std::uint64_t next = std::max(new_epoch(), epoch + 1);
    const std::lock_guard lock(mutex);
    ++stats.restarts;
    epoch = next;
    stats.epoch = epoch;
    counters = {};
    gate = CommandGate(keys.operator_to_robot, epoch, [this] { return config.clock(); });
  }

  void send_nav(Drive& d, const NavSample& sample, std::int64_t t) {
    NavDatagram n;
    n.sequence = d.nav_sequence++;
    n.sample = sample;
    n.position_sigma_m = {0.02F, 0.02F, 0.04F};
    n.attitude_sigma_rad = {0.0005F, 0.0005F, 0.0005F};
    send_udp(SealedStream::kNav, config.ports.nav, encode_nav_datagram(n), d.nav_faults, t);
    {
      const std::lock_guard lock(mutex);
      ++stats.nav_datagrams;
    }
    steer(d.sim.vehicle(), d.driving);  // 100 Hz: the dead man acts within 10 ms
  }

  // The position packet of the batch's navigation sample nearest its time.
  void send_position(Drive& d, const SensorBatch& batch, std::int64_t t) {
    const auto nearest = std::min_element(batch.nav.begin(), batch.nav.end(), [&](const auto& a, const auto& b) {
      return std::llabs(a.stamp_ns - batch.stamp_ns) < std::llabs(b.stamp_ns - batch.stamp_ns);
    });
    send_udp(SealedStream::kPosition, config.ports.position, position_packet_of(*nearest, d.sim.vehicle().speed_mps()),
             d.position_faults, t);
    const std::lock_guard lock(mutex);
    ++stats.position_packets;
  }

  void send_camera(Drive& d, const CameraImage& image, std::int64_t t) {
    if (d.lidar_faults.in_outage(t)) return;
    const std::uint32_t sequence = d.camera_sequence.at(static_cast<std::size_t>(image.camera_index))++;
    queue_frame(StreamFrameType::kCameraJpeg, encode_camera_payload(camera_frame_of(image, sequence, config.jpeg_quality)));
    const std::lock_guard lock(mutex);
    ++stats.camera_frames;
  }

  RobotStatus status(Drive& d) {
    const std::lock_guard lock(mutex);
    const CommandGateCounts& c = gate.counts();
    return {.accepted = c.accepted, .malformed = c.malformed, .forged = c.forged, .replayed = c.replayed,
            .out_of_order = c.out_of_order, .stale = c.stale, .other_session = c.other_session,
            .too_far_ahead = c.too_far_ahead,
            .dead_man_stops = static_cast<std::uint32_t>(stats.dead_man_stops),
            .emergency_stopped = gate.emergency_stopped(), .driving = d.driving,
            .speed_mps = static_cast<float>(d.sim.vehicle().speed_mps())};
  }
};

SimRobot::SimRobot(SimRobotConfig config) {
  if (!config.clock) config.clock = wall_clock_ns;
  impl_ = std::make_unique<Impl>(std::move(config));
  RobotProfile& p = impl_->profile;
  p.name = impl_->config.robot_name;
  p.host = impl_->config.listen_host;
  p.ports = impl_->config.ports;
  p.lidar_model = VelodyneModel::kHdl32e;
  p.rig_imu = make_sim_rig(impl_->config.sim.rig);
}

SimRobot::~SimRobot() { stop(); }

void SimRobot::stop() {
  impl_->stop.store(true);
  impl_->wake.notify_all();
}

RobotProfile SimRobot::profile() const { return impl_->profile; }

SimRobotStats SimRobot::stats() const {
  const std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

void SimRobot::run() {
  Impl& m = *impl_;
  std::thread commands([&] { m.guarded("commands", [&] { m.serve_commands(); }); });
  std::thread stream([&] { m.guarded("stream", [&] { m.serve_stream(); }); });
  Impl::Drive drive(m.config);
  for (std::size_t i = 0; i < drive.sim.size() && !m.stop.load(); ++i) m.send_batch(drive, i);
  m.stop.store(true);
  m.wake.notify_all();
  commands.join();
  stream.join();
}

}  // namespace terrascope::sim
