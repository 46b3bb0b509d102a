// The live link's receiving end: the batch assembler fed by hand with the simulator's own
// packets and navigation (it must give back the simulator's batches, also when the link
// reorders and duplicates packets), its waiting rules on injected times, the $GPRMC stand-in,
// camera frames, recordings; then the RobotLink and the simulated robot on loopback sockets — the robot's
// command gate refusing forged, replayed, stale and out-of-order commands, and its dead man.

#include <fstream>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <cstdio>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "core/base/timestamp.hpp"
#include "core/link/drive_command.hpp"
#include "core/link/link_recording.hpp"
#include "core/link/live_batch_assembler.hpp"
#include "core/link/nav_datagram.hpp"
#include "core/link/link_key.hpp"
#include "core/link/robot_link.hpp"
#include "tests/support/fake_robot.hpp"
#include "core/link/robot_stream.hpp"
#include "sim/sim_robot.hpp"
#include "sim/sim_source.hpp"
#include "core/link/tcp_socket.hpp"
#include "core/link/udp_socket.hpp"
#include "core/sensors/velodyne_packet.hpp"
#include "core/logs/velodyne_pcap_source.hpp"

namespace terrascope {
namespace {

constexpr std::int64_t kMs = 1'000'000;

sim::SimConfig short_drive(double seconds) {
  sim::SimConfig c;
  c.duration_s = seconds;
  c.render_cameras = false;
  return c;
}

// What the simulator sends, in time order, with the receive time each would arrive at.
struct Sent {
  std::int64_t t;
  int kind;  // 0 lidar, 1 nav
  std::vector<std::byte> bytes;
};

std::vector<Sent> what_the_robot_sends(sim::SimSource& s, std::vector<SensorBatch>& batches) {
  std::vector<Sent> out;
  std::int64_t last_nav = INT64_MIN;
  std::uint64_t sequence = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    batches.push_back(s.read(i));
    for (const auto& p : s.packets()) out.push_back({p.stamp_ns, 0, {p.payload.begin(), p.payload.end()}});
    for (const NavSample& n : batches.back().nav) {
      if (n.stamp_ns <= last_nav) continue;
      last_nav = n.stamp_ns;
      NavDatagram d{.sequence = sequence++, .sample = n};
      const auto bytes = encode_nav_datagram(d);
      out.push_back({n.stamp_ns, 1, {bytes.begin(), bytes.end()}});
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const Sent& a, const Sent& b) { return a.t < b.t; });
  return out;
}

std::vector<SensorBatch> assemble(const std::vector<Sent>& sent, const std::shared_ptr<const RigCalibration>& rig,
                                  LiveBatchAssembler& a) {
  a.set_rig(rig);
  std::vector<SensorBatch> got;
  for (const Sent& s : sent) {
    const std::int64_t receive = s.t + 2 * kMs;
    if (s.kind == 0) a.on_lidar(s.bytes, receive);
    if (s.kind == 1) a.on_nav(s.bytes, receive);
    for (SensorBatch& b : a.poll(receive)) got.push_back(std::move(b));
  }
  return got;
}

void expect_same_batches(const std::vector<SensorBatch>& got, const std::vector<SensorBatch>& want) {
  // The last sweep completes only with the next rotation's first packet, which never comes.
  ASSERT_EQ(got.size() + 1, want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    SCOPED_TRACE("batch " + std::to_string(i));
    EXPECT_EQ(got[i].stamp_ns, want[i].stamp_ns);
    ASSERT_EQ(got[i].lidar.points.size(), want[i].lidar.points.size());
    ASSERT_EQ(got[i].lidar.firings.size(), want[i].lidar.firings.size());
    EXPECT_EQ(got[i].lidar.firings.back().stamp_ns, want[i].lidar.firings.back().stamp_ns);
    EXPECT_EQ(got[i].lidar.points[100].x_m, want[i].lidar.points[100].x_m);
    EXPECT_EQ(got[i].packets, want[i].packets);
    // The navigation the simulator's own batch carries.
    ASSERT_EQ(got[i].nav.size(), want[i].nav.size());
    EXPECT_EQ(got[i].nav.front().stamp_ns, want[i].nav.front().stamp_ns);
    EXPECT_EQ(got[i].nav.back().lat_deg, want[i].nav.back().lat_deg);
    EXPECT_EQ(got[i].nav.back().yaw_rad, want[i].nav.back().yaw_rad);
  }
}

TEST(LiveBatchAssembler, GivesBackTheSimulatorsOwnBatches) {
  sim::SimSource s(short_drive(1.5));
  std::vector<SensorBatch> want;
  const std::vector<Sent> sent = what_the_robot_sends(s, want);
  LiveBatchAssembler a;
  const std::vector<SensorBatch> got = assemble(sent, s.rig(), a);
  expect_same_batches(got, want);
  const LinkHealth h = a.health(sent.back().t + 2 * kMs);
  EXPECT_EQ(h.lidar.lost, 0U);
  EXPECT_EQ(h.lidar.rejected, 0U);
  EXPECT_EQ(h.nav.lost, 0U);
  EXPECT_NEAR(h.lidar.latency_ms, 2.0, 0.01);
  EXPECT_NEAR(h.lidar.rate_hz, 1808.0, 40.0);  // HDL-32E: 1 / 552.96 µs
  EXPECT_NEAR(h.nav.rate_hz, 100.0, 3.0);
}

TEST(LiveBatchAssembler, PutsReorderedPacketsBackAndRefusesDuplicates) {
  sim::SimSource s(short_drive(1.5));
  std::vector<SensorBatch> want;
  std::vector<Sent> sent = what_the_robot_sends(s, want);
  std::size_t duplicates = 0;
  std::vector<Sent> faulty;
  for (std::size_t i = 0; i < sent.size(); ++i) {
    faulty.push_back(sent[i]);
    if (sent[i].kind == 0 && i % 13 == 5) {  // now and then a packet twice
      faulty.push_back(sent[i]);
      ++duplicates;
    }
  }
  for (std::size_t i = 10; i + 3 < faulty.size(); i += 17) std::swap(faulty[i], faulty[i + 3]);  // reordered
  for (std::size_t i = 0; i < faulty.size(); ++i) faulty[i].t = sent[std::min(i, sent.size() - 1)].t;
  LiveBatchAssembler a;
  const std::vector<SensorBatch> got = assemble(faulty, s.rig(), a);
  const LinkHealth h = a.health(sent.back().t);
  EXPECT_EQ(h.lidar.lost, 0U);
  EXPECT_EQ(h.lidar.rejected, duplicates);
  // Navigation overtaken by a later datagram is refused (it has no reorder buffer): the
  // batches carry fewer samples, so only the LiDAR is compared.
  ASSERT_EQ(got.size() + 1, want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].lidar.points.size(), want[i].lidar.points.size()) << "batch " << i;
    EXPECT_EQ(got[i].stamp_ns, want[i].stamp_ns);
  }
}

TEST(LiveBatchAssembler, ASweepWaitsForItsNavigationThenGoesWithoutAfterTheWait) {
  sim::SimSource s(short_drive(0.5));
  std::vector<SensorBatch> want;
  const std::vector<Sent> sent = what_the_robot_sends(s, want);
  const std::int64_t first_end = want[0].lidar.firings.back().stamp_ns;
  // The packets up to the one that completes sweep 0 (the first of sweep 1); the reorder
  // buffer is off so that it completes at that packet's arrival.
  auto feed = [&](LiveBatchAssembler& a, std::int64_t nav_until) {
    a.set_rig(s.rig());
    std::size_t packets = 0;
    std::int64_t completed = 0;
    for (const Sent& x : sent) {
      if (x.kind == 1 && x.t <= nav_until) a.on_nav(x.bytes, x.t);
      if (x.kind == 0 && packets < want[0].packets) {
        a.on_lidar(x.bytes, x.t);
        completed = x.t;
        ++packets;
      }
    }
    return completed;
  };
  {  // Navigation only up to 50 ms before the sweep's end: it waits the whole 300 ms.
    LiveBatchAssembler a({.reorder_depth = 0, .wait_ns = 300 * kMs});
    const std::int64_t completed = feed(a, first_end - 50 * kMs);
    EXPECT_TRUE(a.poll(completed).empty());
    EXPECT_TRUE(a.poll(completed + 299 * kMs).empty());
    const std::vector<SensorBatch> got = a.poll(completed + 300 * kMs);
    ASSERT_EQ(got.size(), 1U);
    EXPECT_EQ(got[0].stamp_ns, want[0].stamp_ns);
    EXPECT_LT(got[0].nav.back().stamp_ns, first_end);
  }
  {  // Navigation 20 ms beyond its end: it goes at once.
    LiveBatchAssembler a({.reorder_depth = 0, .wait_ns = 300 * kMs});
    const std::int64_t completed = feed(a, first_end + 20 * kMs);
    const std::vector<SensorBatch> got = a.poll(completed);
    ASSERT_EQ(got.size(), 1U);
    EXPECT_GE(got[0].nav.back().stamp_ns, first_end + 10 * kMs);
  }
}

TEST(LiveBatchAssembler, SweepsWaitForTheProfileThenGoUnregistered) {
  sim::SimSource s(short_drive(1.0));
  std::vector<SensorBatch> want;
  const std::vector<Sent> sent = what_the_robot_sends(s, want);
  LiveBatchAssembler a;  // no rig yet
  for (const Sent& x : sent) {
    if (x.kind == 0) a.on_lidar(x.bytes, x.t);
    if (x.kind == 1) a.on_nav(x.bytes, x.t);
    EXPECT_TRUE(a.poll(x.t).empty());
  }
  const std::int64_t end = sent.back().t;
  a.set_rig(s.rig());  // the profile, 1 s late: every complete sweep still becomes a batch
  EXPECT_EQ(a.poll(end).size(), want.size() - 1);
  EXPECT_EQ(a.health(end).sweeps_without_profile, 0U);
  LiveBatchAssembler b;  // a profile that never comes
  for (const Sent& x : sent) {
    if (x.kind == 0) b.on_lidar(x.bytes, x.t);
  }
  EXPECT_TRUE(b.poll(end + 2'000 * kMs).empty());
  EXPECT_EQ(b.health(end).sweeps_without_profile, 0U);
  (void)b.poll(end + 4'000 * kMs);
  // All of the simulator's sweeps: this quiet poll also lets the packets held for reordering
  // go, among them the first of the rotation after the last, which completes that one too.
  EXPECT_EQ(b.health(end).sweeps_without_profile, want.size());
}

TEST(LiveBatchAssembler, PositionPacketsStandInWithoutANavigationStream) {
  sim::SimSource s(short_drive(3.0));
  LiveBatchAssembler a;
  a.set_rig(s.rig());
  std::vector<SensorBatch> got;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const SensorBatch b = s.read(i);
    for (const auto& p : s.packets()) {
      a.on_lidar(p.payload, p.stamp_ns);
      for (SensorBatch& x : a.poll(p.stamp_ns)) got.push_back(std::move(x));
    }
    RmcFix fix{.utc_ns = b.nav[0].stamp_ns, .valid = true, .lat_deg = b.nav[0].lat_deg, .lon_deg = b.nav[0].lon_deg,
               .speed_mps = 3.87, .course_deg = 90.0};
    const auto us = static_cast<std::uint32_t>((b.nav[0].stamp_ns % 3'600'000'000'000LL) / 1000);
    a.on_position(encode_position_packet(fix, us), b.nav[0].stamp_ns);
  }
  ASSERT_GT(got.size(), 25U);
  // For the first 2 s the link waits for a navigation stream; after, the fixes are navigation.
  EXPECT_TRUE(got[5].nav.empty());
  ASSERT_FALSE(got.back().nav.empty());
  EXPECT_NEAR(got.back().nav.back().yaw_rad, 0.0, 1e-9);  // course 90° (east) is OXTS yaw 0
  EXPECT_EQ(got.back().nav.back().position_mode, 1);
}

// Images wait for their sweep; a robot that sends images and no LiDAR (the red team's: 150
// frames of a 4096 × 4096 camera took the station to 3.9 GB) gets only the budget: the newest 64
// images, at most max_image_bytes, the rest dropped and counted.
TEST(LiveBatchAssembler, ImagesWaitingForTheirSweepStayWithinTheBudget) {
  AssemblerConfig config;
  config.max_image_bytes = 10 * 16 * 16 * 3;  // ten 16 × 16 images
  LiveBatchAssembler a(config);
  for (int i = 0; i < 100; ++i) {
    a.on_camera(CameraImage{.camera_index = 0, .stamp_ns = 1'000 * kMs + i * kMs, .bgr = cv::Mat(16, 16, CV_8UC3)},
                static_cast<std::uint32_t>(i), 100, 1'000 * kMs + i * kMs);
  }
  EXPECT_EQ(a.health(2'000 * kMs).images_over_budget, 90U);
  LiveBatchAssembler b;  // the default: 64 images
  for (int i = 0; i < 100; ++i) {
    b.on_camera(CameraImage{.camera_index = 0, .stamp_ns = 1'000 * kMs + i * kMs, .bgr = cv::Mat(4, 4, CV_8UC3)},
                static_cast<std::uint32_t>(i), 100, 1'000 * kMs + i * kMs);
  }
  EXPECT_EQ(b.health(2'000 * kMs).images_over_budget, 36U);
}

TEST(LiveBatchAssembler, ImagesGoWithTheSweepTheyFallInAndLateOnesWithTheNext) {
  sim::SimSource s(short_drive(1.0));
  std::vector<SensorBatch> want;
  const std::vector<Sent> sent = what_the_robot_sends(s, want);
  LiveBatchAssembler a;
  a.set_rig(s.rig());
  const auto middle = [&](std::size_t i) {
    return (want[i].lidar.firings.front().stamp_ns + want[i].lidar.firings.back().stamp_ns) / 2;
  };
  auto image = [](int camera, std::int64_t t) { return CameraImage{.camera_index = camera, .stamp_ns = t, .bgr = cv::Mat(4, 4, CV_8UC3)}; };
  std::vector<SensorBatch> got;
  bool sent_image = false, sent_late = false;
  for (const Sent& x : sent) {
    if (!sent_image && x.t > middle(2)) {  // in time, during sweep 2
      a.on_camera(image(1, middle(2)), 0, 100, x.t);
      sent_image = true;
    }
    if (!sent_late && got.size() == 5) {  // after batch 4 has gone: one of sweep 3, and one far older
      a.on_camera(image(0, middle(3)), 0, 100, x.t);
      a.on_camera(image(2, want[0].stamp_ns - 2'100 * kMs), 0, 100, x.t);
      sent_late = true;
    }
    if (x.kind == 0) a.on_lidar(x.bytes, x.t);
    if (x.kind == 1) a.on_nav(x.bytes, x.t);
    for (SensorBatch& b : a.poll(x.t)) got.push_back(std::move(b));
  }
  ASSERT_GE(got.size(), 7U);
  EXPECT_TRUE(got[1].images.empty());
  ASSERT_EQ(got[2].images.size(), 1U);
  EXPECT_EQ(got[2].images[0].camera_index, 1);
  EXPECT_TRUE(got[3].images.empty());
  ASSERT_EQ(got[5].images.size(), 1U);  // the late one, with the next batch out
  EXPECT_EQ(got[5].images[0].stamp_ns, middle(3));
  const LinkHealth h = a.health(sent.back().t);
  EXPECT_EQ(h.images_late, 1U);
  EXPECT_EQ(h.images_too_old, 1U);
  EXPECT_EQ(h.camera.received, 3U);
}

// Records what the simulated robot sends over `seconds` into `folder` (made afresh), each
// datagram received 2 ms after it was sent; `more` may add to the recording before it closes.
// Returns the simulator's own batches.
std::vector<SensorBatch> record_drive(const std::filesystem::path& folder, double seconds,
                                      const std::function<void(LinkRecorder&, const std::vector<SensorBatch>&)>& more = {}) {
  sim::SimSource s(short_drive(seconds));
  std::vector<SensorBatch> want;
  const std::vector<Sent> sent = what_the_robot_sends(s, want);
  std::filesystem::remove_all(folder);
  RobotProfile profile;
  profile.rig_imu = *s.rig();
  LinkRecorder recorder(folder, profile);
  for (const Sent& x : sent) recorder.datagram(x.kind == 0 ? profile.ports.lidar : profile.ports.nav, x.t + 2 * kMs, x.bytes);
  if (more) more(recorder, want);
  recorder.close();
  EXPECT_EQ(recorder.datagrams(), sent.size());
  return want;
}

TEST(LinkRecording, PlaysBackAsTheLinkAssembledItAndItsPcapIsAStandardCapture) {
  const std::filesystem::path folder = std::filesystem::temp_directory_path() / "terrascope_link_recording";
  const std::vector<SensorBatch> want = record_drive(folder, 1.5, [](LinkRecorder& recorder, const std::vector<SensorBatch>& batches) {
    CameraFrame f{.camera_index = 1, .sequence = 0, .stamp_ns = batches[3].stamp_ns + 20 * kMs, .jpeg = {}};
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", cv::Mat(493, 659, CV_8UC3, cv::Scalar(0, 128, 255)), jpeg);
    for (auto b : jpeg) f.jpeg.push_back(static_cast<std::byte>(b));
    RobotStreamReader r;
    r.feed(encode_camera_frame(f));
    recorder.frame(*r.next());
    // A frame of another size than the profile's camera: not decoded, and said so once.
    CameraFrame wrong{.camera_index = 0, .sequence = 0, .stamp_ns = batches[4].stamp_ns + 20 * kMs, .jpeg = {}};
    cv::imencode(".jpg", cv::Mat(240, 320, CV_8UC3, cv::Scalar(0, 128, 255)), jpeg);
    for (auto b : jpeg) wrong.jpeg.push_back(static_cast<std::byte>(b));
    r.feed(encode_camera_frame(wrong));
    recorder.frame(*r.next());
    EXPECT_EQ(recorder.dropped(), 0U);  // written on the recorder's thread: counted once written
  });
  ASSERT_TRUE(is_link_recording(folder));
  LinkRecordingSource source(folder);
  // Every sweep, the last one too (the end of the recording completes it).
  ASSERT_EQ(source.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    const SensorBatch b = source.read(i);
    EXPECT_EQ(b.stamp_ns, want[i].stamp_ns);
    EXPECT_EQ(b.lidar.points.size(), want[i].lidar.points.size());
    if (i + 1 < want.size()) {
      EXPECT_EQ(b.nav.size(), want[i].nav.size()) << "batch " << i;
    }
    EXPECT_EQ(b.images.size(), i == 3 ? 1U : 0U) << "batch " << i;
    if (i == 3 && !b.images.empty()) {
      EXPECT_EQ(b.images[0].bgr.cols, 659);
    }
  }
  ASSERT_EQ(source.diagnostics().count(WarningKind::kUnusableImage), 1U);
  EXPECT_NE(source.diagnostics().messages().back().find("not decoded: it is 320 × 240 px"), std::string::npos)
      << source.diagnostics().messages().back();
  EXPECT_EQ(source.read(2).stamp_ns, want[2].stamp_ns);  // backwards: replayed from the start
  for (std::size_t i = 3; i < want.size(); ++i) (void)source.read(i);
  EXPECT_EQ(source.diagnostics().count(WarningKind::kUnusableImage), 1U);  // read twice, counted once
  // The LiDAR part is a capture like any other. A capture's reader keeps its tail as a sweep
  // too: here the first packet of the rotation after the last (the simulator's last batch
  // brought it along).
  VelodynePcapSource capture(folder / "link.pcap");
  ASSERT_EQ(capture.size(), want.size() + 1);
  EXPECT_EQ(capture.stamp_ns(5), want[5].lidar.firings.front().stamp_ns);
  std::filesystem::remove_all(folder);
}

// What the recording's capture reader warns of reaches the recording's diagnostics (so the
// summary's warnings): here a record cut off at the end of link.pcap (a recorder killed while
// writing). The batches before it all play.
TEST(LinkRecording, TheCapturesWarningsReachTheRecordingsDiagnostics) {
  const std::filesystem::path folder = std::filesystem::temp_directory_path() / "terrascope_link_recording_cut";
  const std::vector<SensorBatch> want = record_drive(folder, 1.0);
  {
    std::ofstream pcap(folder / "link.pcap", std::ios::binary | std::ios::app);
    const char part[10] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};  // 10 of a record header's 16 bytes
    pcap.write(part, sizeof part);
  }
  const LinkRecordingSource source(folder);
  EXPECT_EQ(source.size(), want.size());
  EXPECT_EQ(source.diagnostics().count(WarningKind::kTruncated), 1U);
  std::filesystem::remove_all(folder);
}

TEST(UdpSocket, TimesOutAndNamesATakenPort) {
  UdpSocket a(Endpoint{"127.0.0.1", 0});
  std::array<std::byte, 16> buffer{};
  EXPECT_FALSE(a.receive(buffer, std::chrono::milliseconds(10)).has_value());
  UdpSocket sender;
  const std::array<std::byte, 3> hello{std::byte{1}, std::byte{2}, std::byte{3}};
  EXPECT_TRUE(sender.send_to(Endpoint{"127.0.0.1", a.local_port()}, hello));
  EXPECT_EQ(a.receive(buffer, std::chrono::milliseconds(1000)), 3U);
  TcpListener taken(Endpoint{"127.0.0.1", 0});
  try {
    TcpListener again(Endpoint{"127.0.0.1", taken.local_port()});
    FAIL() << "bound twice";
  } catch (const IoError& e) {
    EXPECT_NE(std::string(e.what()).find(std::to_string(taken.local_port())), std::string::npos) << e.what();
  }
}

// A fake robot on loopback: its stream answers the handshake, sends the profile and one camera
// frame, then closes; the link must connect again by itself.
TEST(RobotLink, ReceivesTheStreamAndConnectsAgainWhenItDrops) {
  LinkPorts ports{.lidar = 21520, .position = 21521, .nav = 21522, .stream = 21523, .command = 21524};
  TcpListener robot(Endpoint{"127.0.0.1", ports.stream});
  const std::vector<std::uint8_t> key = make_link_key();
  const LinkKeys keys(key, "fake");
  RobotLinkConfig config;
  config.ports = ports;
  config.link_key = key;
  config.reconnect_period = std::chrono::milliseconds(50);
  RobotLink link(config);
  RobotProfile profile;
  profile.name = "fake";
  profile.rig_imu.T_imu_lidar.translation() = Eigen::Vector3d(0.1, 0.2, 0.3);
  CameraCalibration camera;  // the frames' size: a frame of another size, or of a camera the
  camera.name = "front";     // profile lacks, would be rejected
  camera.width_px = camera.height_px = 8;
  camera.K(0, 0) = camera.K(1, 1) = 10.0;
  profile.rig_imu.cameras.push_back(camera);
  const std::string profile_text = format_robot_profile(profile);
  const auto send_frame = [&](TcpConnection& c, StreamSealer& sealer, int width, std::uint32_t sequence) {
    c.write_all(sealer.seal(StreamFrameType::kProfile, as_bytes_of(profile_text)), std::chrono::seconds(1));
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", cv::Mat(8, width, CV_8UC3, cv::Scalar(10, 20, 30)), jpeg);
    CameraFrame f{.camera_index = 0, .sequence = sequence, .stamp_ns = wall_clock_ns(), .jpeg = {}};
    for (auto b : jpeg) f.jpeg.push_back(static_cast<std::byte>(b));
    c.write_all(sealer.seal(StreamFrameType::kCameraJpeg, encode_camera_payload(f)), std::chrono::seconds(1));
  };
  // Two frames of the profile's size on two connections, then one of another size: rejected,
  // and the link says why.
  const int widths[] = {8, 8, 16};
  for (std::size_t connection = 0; connection < 3; ++connection) {
    std::unique_ptr<TcpConnection> c = robot.accept(std::chrono::seconds(5));
    ASSERT_TRUE(c) << "the link did not connect (" << connection << ")";
    StreamSealer sealer = test::accept_operator(*c, keys, 1000 + connection);
    send_frame(*c, sealer, widths[connection], static_cast<std::uint32_t>(connection));
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (link.health().camera.received < connection + 1 && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    EXPECT_EQ(link.robot_session()->epoch, 1000 + connection);
  }  // each connection closes here
  const LinkHealth h = link.health();
  EXPECT_EQ(h.camera.received, 3U);
  EXPECT_EQ(h.camera.rejected, 1U);
  const Diagnostics d = link.diagnostics();
  ASSERT_EQ(d.count(WarningKind::kUnusableImage), 1U);
  EXPECT_NE(d.messages().at(0).find("a frame of camera front (8 × 8 px) not decoded: it is 16 × 8 px"), std::string::npos)
      << d.messages().at(0);
  EXPECT_GE(h.stream_connects, 3U);
  EXPECT_TRUE(h.profile_received);
  EXPECT_EQ(h.trust.robot, "fake");
  EXPECT_EQ(h.trust.refused(), 0U);
  ASSERT_TRUE(link.rig());
  EXPECT_TRUE(link.rig()->T_imu_lidar.translation().isApprox(Eigen::Vector3d(0.1, 0.2, 0.3)));
}

// The simulated robot on loopback, driven by commands.
TEST(SimRobot, RefusesBadCommandsAndStopsOnTheDeadMan) {
  sim::SimRobotConfig config;
  config.sim = short_drive(6.0);
  config.drive = sim::DriveMode::kCommands;
  config.ports = {.lidar = 21530, .position = 21531, .nav = 21532, .stream = 21533, .command = 21534};
  config.link_key = make_link_key();
  sim::SimRobot robot(config);
  std::thread serving([&] { robot.run(); });
  UdpSocket operator_side;
  const Endpoint to{"127.0.0.1", config.ports.command};
  const LinkMac mac(config.link_key, LinkDirection::kOperatorToRobot, config.robot_name);
  const std::uint64_t robot_epoch = robot.stats().epoch;
  std::uint64_t sequence = 100;
  auto send = [&](DriveCommand c, const LinkMac& with) {
    c.robot_epoch = robot_epoch;
    c.operator_epoch = 7;
    const auto d = encode_drive_command(c, with);
    operator_side.send_to(to, d);
    return d;
  };
  const auto now_ns = wall_clock_ns;
  // 1 s of driving at 20 Hz.
  std::array<std::byte, kDriveCommandBytes> last{};
  for (int i = 0; i < 20; ++i) {
    last = send({.sequence = ++sequence, .stamp_ns = now_ns(), .linear_mps = 2.0F, .angular_radps = 0.0F}, mac);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  operator_side.send_to(to, last);  // replayed
  const LinkMac other(make_link_key(), LinkDirection::kOperatorToRobot, config.robot_name);
  send({.sequence = ++sequence, .stamp_ns = now_ns(), .linear_mps = 5.0F}, other);                     // forged
  send({.sequence = ++sequence, .stamp_ns = now_ns() - 1'000'000'000, .linear_mps = 5.0F}, mac);  // stale
  send({.sequence = 3, .stamp_ns = now_ns(), .linear_mps = 5.0F}, mac);                           // out of order
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  const sim::SimRobotStats s = robot.stats();
  robot.stop();
  serving.join();
  EXPECT_EQ(s.commands.accepted, 20U);
  EXPECT_EQ(s.commands.replayed, 1U);
  EXPECT_EQ(s.commands.forged, 1U);
  EXPECT_EQ(s.commands.stale, 1U);
  EXPECT_EQ(s.commands.out_of_order, 1U);
  EXPECT_EQ(s.dead_man_stops, 1U);
  EXPECT_GE(s.last_stop_delay_ms, 500.0);  // never before the dead-man time
  std::printf("dead man on loopback: stopped %.1f ms after the last valid command (dead man 500 ms)\n",
              s.last_stop_delay_ms);
}

}  // namespace
}  // namespace terrascope
