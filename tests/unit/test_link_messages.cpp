// The robot link's messages and helpers, each against values worked out by hand: the
// navigation datagram, the TCP stream's framing (however reads split it), camera frames, robot
// profiles (TOML round trip, errors with their line, the lever arm), the fault injector and
// the rate meter on injected times.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <regex>
#include <string>

#include "core/base/error.hpp"
#include "core/link/link_faults.hpp"
#include "core/link/link_health.hpp"
#include "core/link/nav_datagram.hpp"
#include "core/link/robot_profile.hpp"
#include "core/link/robot_stream.hpp"
#include "sim/sim_rig.hpp"
#include "core/base/wire_bytes.hpp"

namespace terrascope {
namespace {

NavDatagram a_solution() {
  NavDatagram d;
  d.sequence = 41;
  d.sample.stamp_ns = 1'767'225'600'123'456'789;
  d.sample.lat_deg = 37.5583;
  d.sample.lon_deg = 126.9988;
  d.sample.alt_m = 40.25;
  d.sample.roll_rad = 0.01;
  d.sample.pitch_rad = -0.02;
  d.sample.yaw_rad = 1.5;
  d.sample.vel_north_mps = 1.0;
  d.sample.vel_east_mps = -2.0;
  d.sample.vel_up_mps = 0.5;
  d.sample.position_mode = 4;
  d.sample.num_satellites = 11;
  d.position_sigma_m = {0.03F, 0.04F, 0.1F};
  d.attitude_sigma_rad = {0.001F, 0.002F, 0.003F};
  return d;
}

TEST(NavDatagram, RoundTripsEveryFieldAtItsDocumentedOffset) {
  const auto bytes = encode_nav_datagram(a_solution());
  ASSERT_EQ(bytes.size(), 112U);
  EXPECT_EQ(std::memcmp(bytes.data(), "TSNV", 4), 0);
  EXPECT_EQ(wire::get<std::uint64_t>(bytes.data() + 8), 41U);       // docs/robot-link.md: sequence at 8
  EXPECT_EQ(wire::get<double>(bytes.data() + 24), 37.5583);         // latitude at 24
  EXPECT_EQ(wire::get<float>(bytes.data() + 88), 0.04F);            // east sigma at 88
  Diagnostics diag;
  const auto d = decode_nav_datagram(bytes, diag, "test");
  ASSERT_TRUE(d.has_value());
  EXPECT_EQ(d->sequence, 41U);
  EXPECT_EQ(d->sample.stamp_ns, 1'767'225'600'123'456'789);
  EXPECT_EQ(d->sample.alt_m, 40.25);
  EXPECT_EQ(d->sample.yaw_rad, 1.5);
  EXPECT_EQ(d->sample.vel_east_mps, -2.0);
  EXPECT_EQ(d->sample.position_mode, 4);
  EXPECT_EQ(d->sample.num_satellites, 11);
  EXPECT_NEAR(d->sample.pos_accuracy_m, 0.05, 1e-7);  // hypot(0.03, 0.04)
  EXPECT_EQ(diag.total(), 0U);
}

TEST(NavDatagram, RefusesWhatIsNotOneAndSaysWhere) {
  const auto good = encode_nav_datagram(a_solution());
  Diagnostics diag;
  EXPECT_FALSE(decode_nav_datagram(std::span(good).first(111), diag, "cut").has_value());
  auto bad_magic = good;
  bad_magic[0] = std::byte{'X'};
  EXPECT_FALSE(decode_nav_datagram(bad_magic, diag, "magic").has_value());
  auto nan_lat = good;
  wire::put(nan_lat.data() + 24, std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(decode_nav_datagram(nan_lat, diag, "lat").has_value());
  auto far_lon = good;
  wire::put(far_lon.data() + 32, 181.0);
  EXPECT_FALSE(decode_nav_datagram(far_lon, diag, "lon").has_value());
  auto negative_sigma = good;
  wire::put(negative_sigma.data() + 100, -1.0F);
  EXPECT_FALSE(decode_nav_datagram(negative_sigma, diag, "sigma").has_value());
  EXPECT_EQ(diag.count(WarningKind::kBadRecord), 5U);
  ASSERT_GE(diag.messages().size(), 3U);
  EXPECT_NE(diag.messages()[2].find("latitude"), std::string::npos) << diag.messages()[2];
}

// A stamp the receiver's arithmetic could overflow on (sums and differences of two stamps and
// their periods) is refused where it comes in: in [0, 2^62) only.
TEST(NavDatagram, AStampOutOfRangeIsRefusedAndCameraFramesLikewise) {
  const auto good = encode_nav_datagram(a_solution());
  Diagnostics diag;
  for (const std::int64_t stamp : {std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::min(),
                                   std::int64_t{-1}, wire::kMaxStampNs}) {
    auto forged = good;
    wire::put(forged.data() + 16, stamp);
    EXPECT_FALSE(decode_nav_datagram(forged, diag, "nav").has_value()) << stamp;
  }
  ASSERT_EQ(diag.count(WarningKind::kBadRecord), 4U);
  EXPECT_NE(diag.messages()[0].find("nav: navigation datagram: stamp 9223372036854775807 ns out of range at byte 16"),
            std::string::npos)
      << diag.messages()[0];
  auto latest = good;
  wire::put(latest.data() + 16, wire::kMaxStampNs - 1);
  EXPECT_TRUE(decode_nav_datagram(latest, diag, "nav").has_value());

  CameraFrame f;
  f.jpeg.assign(10, std::byte{1});
  for (const std::int64_t stamp : {std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max()}) {
    f.stamp_ns = stamp;
    const auto frame = encode_camera_frame(f);
    const std::span payload = std::span(frame).subspan(kStreamHeaderBytes);
    EXPECT_FALSE(decode_camera_frame(payload, diag, "camera").has_value()) << stamp;
  }
  EXPECT_NE(diag.messages().back().find("camera: camera frame stamp 9223372036854775807 ns out of range (byte 8)"),
            std::string::npos)
      << diag.messages().back();
}

TEST(RobotStream, FramesComeOutWholeHoweverTheReadsSplitThem) {
  std::vector<std::byte> stream = encode_profile_frame("[robot]\nname = \"x\"\n");
  CameraFrame f;
  f.camera_index = 2;
  f.sequence = 7;
  f.stamp_ns = 123'456'789;
  for (int i = 0; i < 1000; ++i) f.jpeg.push_back(static_cast<std::byte>(i * 7));
  const auto camera = encode_camera_frame(f);
  stream.insert(stream.end(), camera.begin(), camera.end());
  for (const std::size_t chunk : {std::size_t{1}, std::size_t{5}, std::size_t{4096}}) {
    RobotStreamReader reader;
    std::vector<StreamFrame> frames;
    for (std::size_t at = 0; at < stream.size(); at += chunk) {
      reader.feed(std::span(stream).subspan(at, std::min(chunk, stream.size() - at)));
      while (auto frame = reader.next()) frames.push_back(std::move(*frame));
    }
    ASSERT_EQ(frames.size(), 2U) << "chunk " << chunk;
    EXPECT_EQ(frames[0].type, StreamFrameType::kProfile);
    EXPECT_EQ(std::string(reinterpret_cast<const char*>(frames[0].payload.data()), frames[0].payload.size()),
              "[robot]\nname = \"x\"\n");
    EXPECT_EQ(frames[1].type, StreamFrameType::kCameraJpeg);
    Diagnostics diag;
    const auto back = decode_camera_frame(frames[1].payload, diag, "test");
    ASSERT_TRUE(back.has_value());
    EXPECT_EQ(back->camera_index, 2);
    EXPECT_EQ(back->sequence, 7U);
    EXPECT_EQ(back->stamp_ns, 123'456'789);
    EXPECT_EQ(back->jpeg, f.jpeg);
    EXPECT_EQ(reader.buffered_bytes(), 0U);
  }
}

TEST(RobotStream, ABrokenStreamIsAParseErrorNamingTheOffset) {
  const auto frame = encode_profile_frame("abc");
  std::vector<std::byte> stream(frame.begin(), frame.end());
  stream.insert(stream.end(), {std::byte{'N'}, std::byte{'O'}, std::byte{'P'}, std::byte{'E'}});
  stream.resize(stream.size() + 8);
  RobotStreamReader reader;
  reader.feed(stream);
  EXPECT_TRUE(reader.next().has_value());
  try {
    (void)reader.next();
    FAIL() << "no error";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("byte 15"), std::string::npos) << e.what();  // 12 + 3
  }
  auto huge = encode_profile_frame("");
  wire::put(huge.data() + 8, std::uint32_t{kMaxStreamPayloadBytes + 1});
  RobotStreamReader r2;
  r2.feed(huge);
  EXPECT_THROW((void)r2.next(), ParseError);
  Diagnostics diag;
  EXPECT_FALSE(decode_camera_frame(std::vector<std::byte>(16), diag, "empty").has_value());
  EXPECT_EQ(diag.count(WarningKind::kBadRecord), 1U);
}

TEST(RobotStream, TheRobotsStatusRoundTrips) {
  RobotStatus r{.accepted = 1234, .malformed = 1, .forged = 2, .replayed = 3, .out_of_order = 4, .stale = 5,
                .dead_man_stops = 6, .emergency_stopped = true, .driving = false, .speed_mps = 1.25F};
  RobotStreamReader reader;
  reader.feed(encode_status_frame(r));
  const auto frame = reader.next();
  ASSERT_TRUE(frame.has_value());
  EXPECT_EQ(frame->type, StreamFrameType::kStatus);
  Diagnostics diag;
  const auto back = decode_robot_status(frame->payload, diag, "test");
  ASSERT_TRUE(back.has_value());
  EXPECT_EQ(back->accepted, 1234U);
  EXPECT_EQ(back->refused(), 15U);
  EXPECT_EQ(back->dead_man_stops, 6U);
  EXPECT_TRUE(back->emergency_stopped);
  EXPECT_FALSE(back->driving);
  EXPECT_EQ(back->speed_mps, 1.25F);
  EXPECT_FALSE(decode_robot_status(std::span(frame->payload).first(63), diag, "short").has_value());
  EXPECT_EQ(diag.count(WarningKind::kBadRecord), 1U);
}

RobotProfile a_profile() {
  RobotProfile p;
  p.name = "rover-7";
  p.host = "10.0.0.7";
  p.ports.lidar = 2370;
  p.ports.command = 9000;
  p.key_file = "rover.key";
  p.lidar_model = VelodyneModel::kVlp16;
  p.lever_arm_m = {0.5, -0.25, 1.0};
  p.rig_imu = sim::make_sim_rig();
  return p;
}

TEST(RobotProfile, RoundTripsThroughToml) {
  const RobotProfile p = a_profile();
  const RobotProfile q = parse_robot_profile(format_robot_profile(p), "test");
  EXPECT_EQ(q.name, "rover-7");
  EXPECT_EQ(q.host, "10.0.0.7");
  EXPECT_EQ(q.ports.lidar, 2370);
  EXPECT_EQ(q.ports.position, 8308);  // the default
  EXPECT_EQ(q.ports.command, 9000);
  EXPECT_EQ(q.key_file, "rover.key");
  EXPECT_EQ(q.lidar_model, VelodyneModel::kVlp16);
  EXPECT_EQ(q.lever_arm_m, p.lever_arm_m);
  EXPECT_TRUE(q.rig_imu.T_imu_lidar.isApprox(p.rig_imu.T_imu_lidar, 1e-12));
  ASSERT_EQ(q.rig_imu.cameras.size(), 3U);
  for (std::size_t c = 0; c < 3; ++c) {
    EXPECT_EQ(q.rig_imu.cameras[c].name, p.rig_imu.cameras[c].name);
    EXPECT_EQ(q.rig_imu.cameras[c].width_px, 659);
    EXPECT_TRUE(q.rig_imu.cameras[c].K.isApprox(p.rig_imu.cameras[c].K, 1e-12));
    EXPECT_TRUE(q.rig_imu.cameras[c].T_cam_lidar.isApprox(p.rig_imu.cameras[c].T_cam_lidar, 1e-9));
  }
}

TEST(RobotProfile, TheLeverArmMovesTheLidarToTheSolutionsFrame) {
  // A solution reported at an antenna 0.5 m ahead of the IMU: the LiDAR, 1 m ahead of the IMU,
  // is 0.5 m ahead of the antenna (same attitude).
  RobotProfile p;
  p.rig_imu.T_imu_lidar.translation() = Eigen::Vector3d(1.0, 0.0, 0.8);
  p.lever_arm_m = {0.5, 0.0, 0.3};
  EXPECT_TRUE(p.rig().T_imu_lidar.translation().isApprox(Eigen::Vector3d(0.5, 0.0, 0.5)));
}

TEST(RobotProfile, ErrorsNameTheLineAndTheKey) {
  std::string text = format_robot_profile(a_profile());
  auto expect_error = [](const std::string& t, const std::string& part) {
    try {
      (void)parse_robot_profile(t, "robot.toml");
      ADD_FAILURE() << "no error for " << part;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("robot.toml:"), std::string::npos) << e.what();
    }
  };
  expect_error("[robot]\nname = 3\n", "robot.name");
  expect_error("[robot\n", "robot.toml:1");
  expect_error(std::regex_replace(text, std::regex("lidar_port = 2370"), "lidar_port = 70000"), "link.lidar_port");
  // A float where a port goes: toml++ would convert 2.3e69 to an integer without a range check
  // (undefined behaviour; the fuzzer found it), so only integers are ports.
  expect_error(std::regex_replace(text, std::regex("lidar_port = 2370"), "lidar_port = 2.3e69"), "link.lidar_port");
  expect_error(std::regex_replace(text, std::regex("lidar_port = 2370"), "lidar_port = 2370.0"), "link.lidar_port");
  expect_error(std::regex_replace(text, std::regex("rover-7"), std::string(256, 'r')), "robot.name");
  expect_error(std::regex_replace(text, std::regex("VLP-16"), "HDL-64E"), "lidar.model");
  // A rotation scaled by 2 is not one.
  const std::string not_rotation = "[robot]\nname='r'\n[link]\nhost='h'\n[lidar]\nmodel='HDL-32E'\n"
                                   "[lidar.T_imu_lidar]\ntranslation_m=[0,0,0]\nrotation=[[2,0,0],[0,2,0],[0,0,2]]\n";
  expect_error(not_rotation, "lidar.T_imu_lidar.rotation");
}

TEST(LinkFaults, LossReorderDuplicateAndOutageDoWhatTheySay) {
  const std::vector<std::byte> d(10, std::byte{1});
  LinkFaults lossy({.loss = 0.2, .seed = 7});
  for (int i = 0; i < 10000; ++i) (void)lossy.offer(d, i);
  // Binomial(10000, 0.2): σ = 40; 6σ either side.
  EXPECT_NEAR(static_cast<double>(lossy.counts().lost), 2000.0, 240.0);
  EXPECT_EQ(lossy.counts().lost + lossy.counts().sent, 10000U);

  LinkFaults swapping({.reorder = 1.0});
  auto one = [](std::uint8_t v) { return std::vector<std::byte>{std::byte{v}}; };
  EXPECT_TRUE(swapping.offer(one(1), 0).empty());  // held back
  const auto out = swapping.offer(one(2), 1);      // the next one, then the held one
  ASSERT_EQ(out.size(), 2U);
  EXPECT_EQ(out[0], one(2));
  EXPECT_EQ(out[1], one(1));

  LinkFaults doubling({.duplicate = 1.0});
  EXPECT_EQ(doubling.offer(d, 0).size(), 2U);

  LinkFaults down({.outage_start_ns = 100, .outage_ns = 50});
  EXPECT_EQ(down.offer(d, 99).size(), 1U);
  EXPECT_TRUE(down.offer(d, 100).empty());
  EXPECT_TRUE(down.offer(d, 149).empty());
  EXPECT_EQ(down.offer(d, 150).size(), 1U);
  EXPECT_EQ(down.counts().in_outage, 2U);

  EXPECT_THROW(LinkFaults({.loss = 0.31}), ConfigError);
  EXPECT_THROW(LinkFaults({.reorder = -0.1}), ConfigError);
}

TEST(RateMeter, CountsTheLastSecond) {
  RateMeter r;
  constexpr std::int64_t kMs = 1'000'000;
  const std::int64_t t0 = 5'000 * kMs;
  for (int i = 0; i < 20; ++i) r.add(t0 + i * 50 * kMs);  // 20 in 1 s
  EXPECT_DOUBLE_EQ(r.per_second(t0 + 1'000 * kMs), 20.0);
  EXPECT_DOUBLE_EQ(r.per_second(t0 + 1'050 * kMs), 20.0);  // the slot in progress does not count yet
  EXPECT_DOUBLE_EQ(r.per_second(t0 + 1'500 * kMs), 10.0);  // the first 0.5 s has left the window
  EXPECT_DOUBLE_EQ(r.per_second(t0 + 3'000 * kMs), 0.0);
}

}  // namespace
}  // namespace terrascope
