// Writes the seed corpora of fuzz_camera_image, fuzz_link_recording, fuzz_drive_command,
// fuzz_robot_stream and fuzz_link_session with OpenCV's JPEG encoder, the simulator, our own
// LinkRecorder and the link's sealing (no bytes from real recordings):
// make_link_seeds tests/fuzz/corpus
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <span>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "core/link/datagram_seal.hpp"
#include "core/link/drive_command.hpp"
#include "core/link/link_recording.hpp"
#include "core/link/stream_session.hpp"
#include "core/link/nav_datagram.hpp"
#include "core/link/robot_stream.hpp"
#include "sim/sim_source.hpp"
#include "tests/fuzz/link_recording_input.hpp"
#include "tests/fuzz/link_session_input.hpp"

namespace {

namespace fs = std::filesystem;
using Bytes = std::vector<std::byte>;

void write(const fs::path& p, std::span<const std::byte> b) {
  std::ofstream out(p, std::ios::binary);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

Bytes read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  const std::vector<char> c((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  Bytes b(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) b[i] = static_cast<std::byte>(c[i]);
  return b;
}

Bytes jpeg(int width, int height, int type, bool progressive) {
  cv::Mat image(height, width, type);
  cv::randu(image, 0, 255);
  std::vector<std::uint8_t> bytes;
  cv::imencode(".jpg", image, bytes, {cv::IMWRITE_JPEG_PROGRESSIVE, progressive ? 1 : 0, cv::IMWRITE_JPEG_QUALITY, 60});
  Bytes out(bytes.size());
  for (std::size_t i = 0; i < bytes.size(); ++i) out[i] = static_cast<std::byte>(bytes[i]);
  return out;
}

void camera_seeds(const fs::path& dir) {
  fs::create_directories(dir);
  write(dir / "colour_32x24.jpg", jpeg(32, 24, CV_8UC3, false));
  write(dir / "grey_32x24.jpg", jpeg(32, 24, CV_8UC1, false));
  write(dir / "progressive_32x24.jpg", jpeg(32, 24, CV_8UC3, true));
  write(dir / "other_size_16x8.jpg", jpeg(16, 8, CV_8UC3, false));
}

// A 0.35 s simulated drive as the link would record it: every tenth LiDAR packet (losses the
// decoder estimates, and a small input), every navigation datagram, camera frames, a status.
Bytes recording(const fs::path& folder, bool with_cameras) {
  terrascope::sim::SimConfig config;
  config.duration_s = 0.35;
  config.render_cameras = false;
  terrascope::sim::SimSource sim(config);
  const terrascope::RobotProfile profile = terrascope::fuzz::link_recording_profile();
  fs::remove_all(folder);
  {
    terrascope::LinkRecorder recorder(folder, profile);
    std::uint64_t sequence = 0, packet = 0;
    std::int64_t last_nav = INT64_MIN;
    std::uint32_t frame = 0;
    auto put_frame = [&](std::span<const std::byte> bytes) {
      terrascope::RobotStreamReader r;
      r.feed(bytes);
      recorder.frame(*r.next());
    };
    for (std::size_t i = 0; i < sim.size(); ++i) {
      const terrascope::SensorBatch b = sim.read(i);
      for (const auto& p : sim.packets()) {
        if (packet++ % 10 == 0) recorder.datagram(profile.ports.lidar, p.stamp_ns + 2'000'000, p.payload);
      }
      for (const terrascope::NavSample& n : b.nav) {
        if (n.stamp_ns <= last_nav) continue;
        last_nav = n.stamp_ns;
        recorder.datagram(profile.ports.nav, n.stamp_ns + 2'000'000,
                          terrascope::encode_nav_datagram({.sequence = sequence++, .sample = n}));
      }
      if (with_cameras) {
        put_frame(terrascope::encode_camera_frame(
            {.camera_index = 0, .sequence = frame++, .stamp_ns = b.stamp_ns + 20'000'000, .jpeg = jpeg(32, 24, CV_8UC3, false)}));
      }
    }
    if (with_cameras) put_frame(terrascope::encode_status_frame({.accepted = 3, .speed_mps = 1.5F}));
    recorder.close();
  }
  const Bytes pcap = read(folder / "link.pcap"), stream = read(folder / "stream.bin");
  Bytes out;
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::byte>((pcap.size() >> (8 * i)) & 0xFF));
  out.insert(out.end(), pcap.begin(), pcap.end());
  out.insert(out.end(), stream.begin(), stream.end());
  fs::remove_all(folder);
  return out;
}

void link_recording_seeds(const fs::path& dir) {
  fs::create_directories(dir);
  const fs::path scratch = fs::temp_directory_path() / "terrascope_link_seed";
  write(dir / "drive_with_cameras.bin", recording(scratch, true));
  write(dir / "drive_lidar_and_nav.bin", recording(scratch, false));
}

Bytes operator+(Bytes a, std::span<const std::byte> b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// Commands of the seeds' session on the seeds' clock: a drive, then an emergency stop.
void drive_command_seeds(const fs::path& dir) {
  using namespace terrascope;
  fs::create_directories(dir);
  const LinkMac mac = fuzz::operator_mac();
  Bytes drive, stop;
  for (std::uint64_t i = 1; i <= 3; ++i) {
    const DriveCommand c{.robot_epoch = fuzz::kRobotEpoch, .operator_epoch = fuzz::kOperatorEpoch, .sequence = i,
                         .stamp_ns = fuzz::kNow, .linear_mps = 1.0F, .angular_radps = 0.1F};
    drive = drive + encode_drive_command(c, mac);
    DriveCommand s = c;
    s.emergency_stop = true;
    s.linear_mps = 0.0F;
    stop = stop + encode_drive_command(i < 3 ? c : s, mac);
  }
  write(dir / "drive", drive);
  write(dir / "drive_then_stop", stop);
}

// A connection's frames after the handshake, tagged with the seeds' connection key.
void robot_stream_seeds(const fs::path& dir) {
  using namespace terrascope;
  fs::create_directories(dir);
  const std::string profile = format_robot_profile(fuzz::link_recording_profile());
  StreamSealer a = fuzz::stream_sealer();
  write(dir / "tagged_profile_only", a.seal(StreamFrameType::kProfile, as_bytes_of(profile)));
  StreamSealer b = fuzz::stream_sealer();
  Bytes all = b.seal(StreamFrameType::kProfile, as_bytes_of(profile));
  all = all + b.seal(StreamFrameType::kCameraJpeg,
                     encode_camera_payload({.camera_index = 0, .sequence = 1, .stamp_ns = fuzz::kNow, .jpeg = jpeg(32, 24, CV_8UC3, false)}));
  all = all + b.seal(StreamFrameType::kStatus, encode_status_payload({.accepted = 3, .speed_mps = 1.5F}));
  write(dir / "tagged_profile_camera_status", all);
}

// Sealed datagrams of the seeds' session, [u16 length][bytes] each; and a handshake's frames.
void link_session_seeds(const fs::path& dir) {
  using namespace terrascope;
  fs::create_directories(dir);
  const LinkMac mac = fuzz::robot_mac();
  Bytes datagrams;
  const auto put = [&](std::span<const std::byte> d) {
    const auto n = static_cast<std::uint16_t>(d.size());
    datagrams.push_back(static_cast<std::byte>(n & 0xFF));
    datagrams.push_back(static_cast<std::byte>(n >> 8));
    datagrams = datagrams + d;
  };
  const Bytes packet(1206, std::byte{0x42}), nav(112, std::byte{0x07});
  for (std::uint64_t i = 1; i <= 3; ++i) put(seal_datagram(mac, SealedStream::kLidar, fuzz::kRobotEpoch, i, packet));
  put(seal_datagram(mac, SealedStream::kNav, fuzz::kRobotEpoch, 1, nav));
  put(seal_datagram(mac, SealedStream::kNav, fuzz::kRobotEpoch, 1, nav));  // a replay
  write(dir / "sealed_datagrams", datagrams);
  const LinkKeys keys(fuzz::link_key(), fuzz::kRobot);
  OperatorHandshake station(fuzz::link_key(), fuzz::kRobot, fuzz::kOperatorEpoch);
  RobotHandshake robot(keys, fuzz::kRobotEpoch);
  const Bytes hello = station.hello();
  RobotStreamReader r(RobotStreamReader::Mode::kLink);
  r.feed(hello);
  const Bytes welcome = robot.on_hello(*r.next());
  r.feed(welcome);
  const Bytes auth = station.on_welcome(*r.next());
  write(dir / "handshake", hello + welcome + auth);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_link_seeds CORPUS_DIR\n");
    return 2;
  }
  const fs::path root(argv[1]);
  camera_seeds(root / "camera_image");
  link_recording_seeds(root / "link_recording");
  drive_command_seeds(root / "drive_command");
  robot_stream_seeds(root / "robot_stream");
  link_session_seeds(root / "link_session");
  return 0;
}
