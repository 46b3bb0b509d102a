// The robot link under attack, on loopback (docs/link-security.md's threat model): forged,
// replayed, other-session, far-future and far-ahead navigation, datagrams from another sender, a
// flood of Velodyne-shaped datagrams, a rogue stream client, a fake robot sending forged,
// replayed, huge, malformed and endless frames, another socket taking a port. In each the
// operator station keeps running with flat memory, counts what it refused, and maps the genuine
// data. (The command channel's attacks are in test_drive_command.cpp.)

#include <gtest/gtest.h>

#include <sys/socket.h>
#include <netinet/in.h>
#include <arpa/inet.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <functional>
#include <limits>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "core/base/timestamp.hpp"
#include "core/base/process_memory.hpp"
#include "core/link/link_key.hpp"
#include "core/link/nav_datagram.hpp"
#include "core/link/robot_link.hpp"
#include "core/sensors/velodyne_packet.hpp"
#include "sim/sim_robot.hpp"
#include "sim/sim_source.hpp"
#include "tests/support/fake_robot.hpp"

namespace terrascope {
namespace {

using namespace std::chrono_literals;
constexpr std::int64_t kMs = 1'000'000;

// Waits (at most 5 s) until `done`.
template <typename Done>
bool eventually(Done done) {
  const auto deadline = std::chrono::steady_clock::now() + 5s;
  while (!done()) {
    if (std::chrono::steady_clock::now() > deadline) return false;
    std::this_thread::sleep_for(10ms);
  }
  return true;
}

// The robot's stream served on a thread: one operator's handshake, the profile, then the
// connection held until the test ends.
struct StreamServer {
  test::FakeRobot& robot;
  RobotProfile profile;
  std::atomic<bool> done{false};
  std::thread thread;
  StreamServer(test::FakeRobot& r, RobotProfile p) : robot(r), profile(std::move(p)) {
    thread = std::thread([this] {
      std::unique_ptr<TcpConnection> c = robot.listener.accept(5s);
      if (!c) return;
      StreamSealer sealer = test::accept_operator(*c, robot.keys, robot.epoch);
      c->write_all(sealer.seal(StreamFrameType::kProfile, as_bytes_of(format_robot_profile(profile))), 1s);
      while (!done.load()) std::this_thread::sleep_for(10ms);
    });
  }
  ~StreamServer() {
    done.store(true);
    thread.join();
  }
};

// Five ports from `base`: LiDAR, position, navigation, stream, commands.
LinkPorts ports_at(std::uint16_t base) {
  return {.lidar = base, .position = static_cast<std::uint16_t>(base + 1), .nav = static_cast<std::uint16_t>(base + 2),
          .stream = static_cast<std::uint16_t>(base + 3), .command = static_cast<std::uint16_t>(base + 4)};
}

// The station's link to a robot of this key on these ports.
RobotLinkConfig keyed(const LinkPorts& ports, const std::vector<std::uint8_t>& key) {
  RobotLinkConfig c;
  c.ports = ports;
  c.link_key = key;
  return c;
}

RobotProfile sim_profile(const sim::SimSource& s, const std::string& name) {
  RobotProfile p;
  p.name = name;
  p.rig_imu = *s.rig();
  return p;
}

TEST(LinkAttack, ForgedReplayedStaleAndForeignDatagramsAreRefusedAndTheGenuineDriveIsMapped) {
  const LinkPorts ports = ports_at(21610);
  const std::vector<std::uint8_t> key = make_link_key();
  sim::SimConfig config;
  config.duration_s = 1.5;
  config.render_cameras = false;
  config.start_stamp_ns = wall_clock_ns();
  sim::SimSource sim(config);
  test::FakeRobot robot(key, "rover-7", 500, ports);
  RobotLinkConfig link_config = keyed(ports, key);
  link_config.max_batches_waiting = 64;  // read at the end: none may go for want of a reader
  RobotLink link(link_config);
  StreamServer stream(robot, sim_profile(sim, "rover-7"));
  ASSERT_TRUE(eventually([&] { return link.robot_session().has_value(); })) << "no handshake";

  UdpSocket attacker;                                // on the robot's own address (the same host)
  UdpSocket elsewhere(Endpoint{"127.0.0.2", 0});     // another address
  const Endpoint nav_port{"127.0.0.1", ports.nav};
  const LinkMac other_key(make_link_key(), LinkDirection::kRobotToOperator, "rover-7");
  std::size_t genuine_nav = 0, flood = 0;
  std::int64_t last_nav = std::numeric_limits<std::int64_t>::min();
  std::vector<std::byte> captured;  // a genuine sealed datagram, as an eavesdropper keeps it
  const auto start = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < sim.size(); ++i) {
    std::this_thread::sleep_until(start + std::chrono::milliseconds(100 * i));
    const SensorBatch b = sim.read(i);
    for (const auto& p : sim.packets()) robot.send(ports.lidar, robot.sealed(SealedStream::kLidar, p.payload));
    for (const NavSample& n : b.nav) {
      if (n.stamp_ns <= last_nav) continue;
      last_nav = n.stamp_ns;
      const auto message = encode_nav_datagram({.sequence = genuine_nav, .sample = n});
      const auto d = robot.sealed(SealedStream::kNav, message);
      robot.send(ports.nav, d);
      ++genuine_nav;
      if (captured.empty()) captured = d;
    }
    if (i == 3) {
      NavDatagram future{.sequence = 1'000'000, .sample = b.nav.back()};
      future.sample.stamp_ns += 3'600'000 * kMs;  // an hour ahead: the attack that made every later one "not newer"
      attacker.send_to(nav_port, encode_nav_datagram(future));                                   // unsealed
      attacker.send_to(nav_port, seal_datagram(other_key, SealedStream::kNav, 500, 99, encode_nav_datagram(future)));  // another key
      attacker.send_to(nav_port, captured);                                                      // replayed
      attacker.send_to(nav_port, seal_datagram(robot.keys.robot_to_operator, SealedStream::kNav, 499, 7,
                                               encode_nav_datagram(future)));                    // an old session's
      attacker.send_to(nav_port, seal_datagram(robot.keys.robot_to_operator, SealedStream::kNav, 500,
                                               std::numeric_limits<std::uint64_t>::max(), encode_nav_datagram(future)));
      robot.send(ports.nav, robot.sealed(SealedStream::kNav, encode_nav_datagram(future)));   // authentic, an hour ahead
      elsewhere.send_to(nav_port, robot.sealed(SealedStream::kNav, encode_nav_datagram(future)));  // from another address
    }
    if (i == 4) {  // the LiDAR's and the position packets' streams: a genuine one, then it replayed and one forged
      const auto packet = robot.sealed(SealedStream::kLidar, sim.packets().front().payload);
      attacker.send_to(Endpoint{"127.0.0.1", ports.lidar}, packet);  // taken before? no: a later counter, new
      attacker.send_to(Endpoint{"127.0.0.1", ports.lidar}, packet);  // replayed
      attacker.send_to(Endpoint{"127.0.0.1", ports.lidar},
                       seal_datagram(other_key, SealedStream::kLidar, 500, 1'000'000, sim.packets().front().payload));
      RmcFix fix{.utc_ns = b.stamp_ns, .valid = true, .lat_deg = 49.0, .lon_deg = 8.4, .speed_mps = 3.9, .course_deg = 90.0};
      const auto position = robot.sealed(SealedStream::kPosition, encode_position_packet(fix, 0));
      robot.send(ports.position, position);
      attacker.send_to(Endpoint{"127.0.0.1", ports.position}, position);  // replayed
      attacker.send_to(Endpoint{"127.0.0.1", ports.position},
                       seal_datagram(other_key, SealedStream::kPosition, 500, 1'000'000, encode_position_packet(fix, 0)));
    }
    if (i == 5) {  // 2,000 Velodyne-shaped datagrams from anywhere
      const std::vector<std::byte> fake(1206, std::byte{0xFF});
      for (int k = 0; k < 2000; ++k) flood += attacker.send_to(Endpoint{"127.0.0.1", ports.lidar}, fake) ? 1U : 0U;
    }
  }
  std::vector<SensorBatch> batches;
  while (auto b = link.next_batch(1500ms)) batches.push_back(std::move(*b));
  const LinkHealth h = link.health();
  const LinkTrust& t = h.trust;
  std::printf("lidar %zu received %zu lost %zu rejected; %zu datagrams dropped, %zu before session\n", h.lidar.received,
              h.lidar.lost, h.lidar.rejected, h.datagrams_dropped, t.before_session);
  std::printf("attacked link: %zu batches; nav %zu of %zu genuine; refused %zu forged, %zu replayed, %zu too far ahead, "
              "%zu stale, %zu foreign\n", batches.size(), h.nav.received, genuine_nav, t.forged, t.replayed,
              t.too_far_ahead, t.stale, t.foreign_sender);
  EXPECT_EQ(t.forged, 4 + flood);  // navigation 2, LiDAR 1, position 1, the flood
  EXPECT_EQ(t.replayed, 4U);       // navigation: the captured one and the old session's; LiDAR 1, position 1
  EXPECT_EQ(t.too_far_ahead, 1U);
  EXPECT_EQ(t.stale, 1U);
  EXPECT_EQ(t.foreign_sender, 1U);
  EXPECT_EQ(h.nav.received, genuine_nav);  // every genuine one taken, none of the attacker's
  EXPECT_EQ(h.nav.rejected, 0U);
  EXPECT_EQ(h.nav.lost, 0U);
  EXPECT_EQ(h.batches_dropped, 0U);
  ASSERT_GE(batches.size(), sim.size() - 2);
  for (const SensorBatch& b : batches) EXPECT_FALSE(b.nav.empty()) << "batch at " << b.stamp_ns << " without navigation";
}

// A client that connects first and never completes the handshake (or cannot) holds nothing: the
// robot closes it within 2 s, serves the genuine operator at once, and never sends it a frame.
TEST(LinkAttack, ARogueStreamClientGetsNothingAndDelaysNobody) {
  sim::SimRobotConfig config;
  config.sim.duration_s = 8.0;
  config.sim.render_cameras = false;
  config.drive = sim::DriveMode::kRoute;
  config.ports = ports_at(21620);
  config.link_key = make_link_key();
  sim::SimRobot robot(config);
  std::thread serving([&] { robot.run(); });
  const Endpoint stream{"127.0.0.1", config.ports.stream};
  std::unique_ptr<TcpConnection> silent = TcpConnection::connect(stream, 1s);
  std::unique_ptr<TcpConnection> keyless = TcpConnection::connect(stream, 1s);
  OperatorHandshake wrong(make_link_key(), "", 1);
  keyless->write_all(wrong.hello(), 1s);
  const auto t0 = std::chrono::steady_clock::now();
  RobotLink link(keyed(config.ports, config.link_key));
  ASSERT_TRUE(eventually([&] { return link.profile().has_value(); })) << "the genuine operator got no profile";
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // The keyless client: a welcome (which proves the robot to whoever has the key), then nothing.
  RobotStreamReader reader(RobotStreamReader::Mode::kLink);
  const StreamFrame welcome = test::next_frame(*keyless, reader, 2s);
  EXPECT_EQ(welcome.type, StreamFrameType::kWelcome);
  EXPECT_THROW(wrong.on_welcome(welcome), AuthError);
  std::vector<std::byte> buffer(4096);
  std::optional<std::size_t> n;
  const auto until = std::chrono::steady_clock::now() + 4s;
  do {
    n = silent->read(buffer, 100ms);
  } while (n && *n == 0 && std::chrono::steady_clock::now() < until);
  EXPECT_FALSE(n.has_value()) << "the robot kept a silent client open for 4 s (or sent it " << n.value_or(0) << " bytes)";
  const sim::SimRobotStats s = robot.stats();
  robot.stop();
  serving.join();
  std::printf("rogue clients: the operator had the profile after %.2f s; the robot refused %zu connections\n", waited,
              s.stream_refused);
  EXPECT_LT(waited, 2.0);
  EXPECT_GE(s.stream_refused, 1U);
  EXPECT_EQ(s.stream_clients, 1U);
  EXPECT_TRUE(link.profile()->key_file.empty());  // and the robot names no local path
}

// A fake robot with the key that sends, for each kind of frame (profile, camera, status), one
// with a wrong tag, and on the next connection that frame as the first connection sealed it (a
// replay from another connection); then a status frame without a tag ("EMERGENCY STOPPED"), then
// a header claiming more than 16 MiB: each ends its connection, counted; none of it is taken.
TEST(LinkAttack, ForgedReplayedAndHugeStreamFramesEndTheirConnectionAndAreNotTaken) {
  const LinkPorts ports = ports_at(21630);
  const std::vector<std::uint8_t> key = make_link_key();
  test::FakeRobot robot(key, "rover-7", 42, ports);
  RobotLinkConfig config = keyed(ports, key);
  config.reconnect_period = 50ms;
  RobotLink link(config);
  RobotStatus stopped;
  stopped.emergency_stopped = true;
  RobotProfile profile;
  profile.name = "rover-7";
  const std::string profile_text = format_robot_profile(profile);
  std::vector<std::uint8_t> jpeg;
  cv::imencode(".jpg", cv::Mat(48, 64, CV_8UC3, cv::Scalar(9, 9, 9)), jpeg);
  CameraFrame camera{.camera_index = 0, .sequence = 0, .stamp_ns = wall_clock_ns(), .jpeg = {}};
  for (auto b : jpeg) camera.jpeg.push_back(static_cast<std::byte>(b));
  const std::pair<StreamFrameType, std::vector<std::byte>> kinds[] = {
      {StreamFrameType::kProfile, std::vector<std::byte>(as_bytes_of(profile_text).begin(), as_bytes_of(profile_text).end())},
      {StreamFrameType::kCameraJpeg, encode_camera_payload(camera)},
      {StreamFrameType::kStatus, encode_status_payload(stopped)}};
  std::size_t connection = 0;
  const auto next = [&](const std::function<std::vector<std::byte>(StreamSealer&)>& frame_for) {
    std::unique_ptr<TcpConnection> c = robot.listener.accept(5s);
    ASSERT_TRUE(c) << "no connection " << connection;
    StreamSealer sealer = test::accept_operator(*c, robot.keys, robot.epoch);
    c->write_all(frame_for(sealer), 1s);
    ++connection;
    ASSERT_TRUE(eventually([&] { return link.health().stream_connects >= connection && !link.health().stream_connected; }))
        << "connection " << connection << " was not dropped";
  };
  for (const auto& kind : kinds) {
    std::vector<std::byte> recorded;
    next([&](StreamSealer& sealer) {
      recorded = sealer.seal(kind.first, kind.second);
      std::vector<std::byte> forged = recorded;
      forged.back() ^= std::byte{1};  // the tag altered
      return forged;
    });
    next([&](StreamSealer&) { return recorded; });  // sealed for the connection before: another key
  }
  next([&](StreamSealer&) {
    std::vector<std::byte> frame = encode_status_frame(stopped);  // no tag at all
    frame.resize(frame.size() + kStreamTagBytes);
    return frame;
  });
  next([&](StreamSealer&) {
    std::vector<std::byte> frame = encode_stream_frame(StreamFrameType::kCameraJpeg, {});
    const std::uint32_t huge = (16U << 20) + 1;
    std::memcpy(frame.data() + 8, &huge, sizeof huge);
    return frame;
  });
  const LinkHealth h = link.health();
  EXPECT_EQ(h.trust.frames_forged, 7U);
  EXPECT_EQ(h.stream_connects, 8U);
  EXPECT_FALSE(link.profile().has_value()) << "a profile that was not the robot's was taken";
  EXPECT_EQ(h.camera.received, 0U);
  EXPECT_FALSE(link.robot_status().has_value()) << "a status frame that was not the robot's was taken";
  EXPECT_NE(h.last_error.find("16777217"), std::string::npos) << h.last_error;
}

// Frames that cost memory if taken: PNGs whose header says 40000 × 40000, 2000 × 2000 images
// stamped in the future, JPEGs of another size than the camera's — 150 of each, endlessly fast:
// none is decoded into memory, the station's resident memory stays flat.
TEST(LinkAttack, FramesMeantToExhaustMemoryAreRefusedAndMemoryStaysFlat) {
  const LinkPorts ports = ports_at(21640);
  const std::vector<std::uint8_t> key = make_link_key();
  test::FakeRobot robot(key, "rover-7", 43, ports);
  RobotLinkConfig config = keyed(ports, key);
  RobotProfile profile;
  profile.name = "rover-7";
  CameraCalibration camera;
  camera.name = "front";
  camera.width_px = 64;
  camera.height_px = 48;
  camera.K(0, 0) = camera.K(1, 1) = 50.0;
  profile.rig_imu.cameras.push_back(camera);
  config.profile = profile;
  RobotLink link(config);
  std::unique_ptr<TcpConnection> c = robot.listener.accept(5s);
  ASSERT_TRUE(c);
  StreamSealer sealer = test::accept_operator(*c, robot.keys, robot.epoch);
  const auto bytes_of = [](const std::vector<std::uint8_t>& v) {
    std::vector<std::byte> out(v.size());
    std::memcpy(out.data(), v.data(), v.size());
    return out;
  };
  std::vector<std::uint8_t> png, big_jpeg;
  cv::imencode(".png", cv::Mat(2000, 2000, CV_8UC3, cv::Scalar(1, 2, 3)), png);
  cv::imencode(".jpg", cv::Mat(2000, 2000, CV_8UC3, cv::Scalar(1, 2, 3)), big_jpeg);
  std::vector<std::uint8_t> forged_png = png;  // IHDR's width and height, big-endian at 16 and 20
  const std::uint32_t side = htonl(40000);
  std::memcpy(forged_png.data() + 16, &side, 4);
  std::memcpy(forged_png.data() + 20, &side, 4);
  const std::size_t rss_before = resident_set_bytes().value_or(0);
  const std::int64_t now = wall_clock_ns();
  std::uint32_t sequence = 0;
  for (int round = 0; round < 150; ++round) {
    for (const auto* image : {&png, &forged_png, &big_jpeg}) {
      CameraFrame f{.camera_index = 0, .sequence = sequence++, .stamp_ns = now, .jpeg = bytes_of(*image)};
      c->write_all(sealer.seal(StreamFrameType::kCameraJpeg, encode_camera_payload(f)), 1s);
    }
    CameraFrame future{.camera_index = 0, .sequence = sequence++, .stamp_ns = now + 3'600'000 * kMs, .jpeg = bytes_of(png)};
    c->write_all(sealer.seal(StreamFrameType::kCameraJpeg, encode_camera_payload(future)), 1s);
  }
  ASSERT_TRUE(eventually([&] {
    const LinkHealth h = link.health();
    return h.camera.received + h.trust.images_dropped + h.trust.stale >= 600;
  }));
  const std::size_t rss_after = resident_set_bytes().value_or(0);
  const LinkHealth h = link.health();
  std::printf("memory attack: %zu frames taken (%zu rejected), %zu over the waiting queue's 64, %zu stale; resident "
              "%.0f MB before, %.0f MB after\n", h.camera.received, h.camera.rejected, h.trust.images_dropped,
              h.trust.stale, static_cast<double>(rss_before) / 1e6, static_cast<double>(rss_after) / 1e6);
  EXPECT_EQ(h.trust.stale, 150U);
  EXPECT_EQ(h.camera.received + h.trust.images_dropped, 450U);
  EXPECT_EQ(h.camera.rejected, h.camera.received);  // none decoded
  EXPECT_LT(rss_after, rss_before + (40U << 20))
      << "memory grew by " << static_cast<double>(rss_after - rss_before) / 1e6 << " MB";
  const Diagnostics d = link.diagnostics();
  EXPECT_EQ(d.count(WarningKind::kUnusableImage), 450U);  // each named, the dropped ones too
}

// Malformed frames by the hundred thousand (the red team's: 2.6 M one-byte status frames took the
// station from 92 to 368 MB, each one's warning kept): counted, a few messages of each kind kept.
TEST(LinkAttack, MalformedFramesByTheHundredThousandKeepTheirMessagesBounded) {
  const LinkPorts ports = ports_at(21660);
  const std::vector<std::uint8_t> key = make_link_key();
  test::FakeRobot robot(key, "rover-7", 44, ports);
  RobotLink link(keyed(ports, key));
  std::unique_ptr<TcpConnection> c = robot.listener.accept(5s);
  ASSERT_TRUE(c);
  StreamSealer sealer = test::accept_operator(*c, robot.keys, robot.epoch);
  constexpr std::size_t kFrames = 100'000;
  std::vector<std::byte> burst;
  for (std::size_t i = 0; i < kFrames; ++i) {
    const auto f = sealer.seal(StreamFrameType::kStatus, std::vector<std::byte>(1));
    burst.insert(burst.end(), f.begin(), f.end());
  }
  c->write_all(burst, 10s);
  ASSERT_TRUE(eventually([&] { return link.diagnostics().count(WarningKind::kBadRecord) >= kFrames; }))
      << link.diagnostics().count(WarningKind::kBadRecord) << " counted";
  const Diagnostics d = link.diagnostics();
  EXPECT_EQ(d.count(WarningKind::kBadRecord), kFrames);
  EXPECT_LE(d.messages().size(), Diagnostics::kMessagesKeptPerKind * static_cast<std::size_t>(WarningKind::kCount));
  EXPECT_FALSE(link.robot_status().has_value());
}

// Another socket — with SO_REUSEADDR and SO_REUSEPORT, as a local user would try — cannot bind
// a port the station holds; and a port another holds first stops the station with its name.
TEST(LinkAttack, AnotherSocketCannotTakeAPortAndATakenPortIsNamed) {
  const LinkPorts ports = ports_at(21650);
  const RobotLinkConfig config = keyed(ports, make_link_key());
  {
    RobotLink link(config);
    for (const std::uint16_t port : {ports.lidar, ports.position, ports.nav}) {
      const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
      const int one = 1;
      ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
      ::setsockopt(fd, SOL_SOCKET, SO_REUSEPORT, &one, sizeof one);
      for (const char* host : {"127.0.0.1", "0.0.0.0"}) {
        sockaddr_in a{};
        a.sin_family = AF_INET;
        a.sin_port = htons(port);
        ::inet_pton(AF_INET, host, &a.sin_addr);
        EXPECT_NE(::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0) << "bound " << host << ":" << port;
      }
      ::close(fd);
    }
  }
  UdpSocket first(Endpoint{"127.0.0.1", ports.nav});
  try {
    RobotLink link(config);
    FAIL() << "the station started on a port another socket holds";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(ports.nav)), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace terrascope
