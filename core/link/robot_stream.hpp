#pragma once
// The robot link's TCP stream (docs/robot-link.md): the robot listens (port 8311 by default)
// and sends length-prefixed frames to the operator that connects — first its robot profile
// (TOML text), then camera frames (JPEG, with the camera's index, a sequence number and the
// exposure time) and now and then its status (what its command gate accepted and refused). A 659 × 493 JPEG is larger than one UDP datagram, hence a stream.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/base/error.hpp"

namespace terrascope {

// 1–3 are the robot's data; 4–6 the handshake that authenticates a connection (stream_session.hpp).
enum class StreamFrameType : std::uint8_t { kProfile = 1, kCameraJpeg = 2, kStatus = 3, kHello = 4, kWelcome = 5, kAuth = 6 };

inline constexpr std::size_t kStreamHeaderBytes = 12;
inline constexpr std::size_t kStreamTagBytes = 32;  // after each data frame's payload, on the link
inline constexpr std::size_t kMaxStreamPayloadBytes = 16U << 20;  // larger is a broken stream

struct StreamFrame {
  StreamFrameType type = StreamFrameType::kProfile;
  std::vector<std::byte> payload;
  std::array<std::byte, kStreamHeaderBytes> header{};  // as read: what the tag covers with the payload
  std::array<std::byte, kStreamTagBytes> tag{};        // on the link, after the handshake
};

struct CameraFrame {
  int camera_index = 0;        // into the profile's cameras
  std::uint32_t sequence = 0;  // per camera, +1 per frame
  std::int64_t stamp_ns = 0;   // exposure time (the navigation clock)
  std::vector<std::byte> jpeg;
};

// What the robot's side of the command channel reports (about once a second): what its gate
// made of the commands, whether it is stopped, how fast it goes.
struct RobotStatus {
  std::uint64_t accepted = 0, malformed = 0, forged = 0, replayed = 0, out_of_order = 0, stale = 0;
  std::uint64_t other_session = 0, too_far_ahead = 0;
  std::uint32_t dead_man_stops = 0;
  bool emergency_stopped = false;
  bool driving = false;  // driving by a valid command now
  float speed_mps = 0.0F;
  std::uint64_t refused() const {
    return malformed + forged + replayed + out_of_order + stale + other_session + too_far_ahead;
  }
};
inline constexpr std::size_t kStatusPayloadBytes = 80;
inline constexpr std::size_t kStatusV1PayloadBytes = 64;  // before the sessions (recordings)

std::vector<std::byte> encode_status_payload(const RobotStatus& status);
std::vector<std::byte> encode_status_frame(const RobotStatus& status);  // untagged (a recording's)
// Nothing, with a counted kBadRecord warning, when the payload is not 80 bytes (64: a recording's,
// from before the sessions) or the speed is not finite.
std::optional<RobotStatus> decode_robot_status(std::span<const std::byte> payload, Diagnostics& diagnostics,
                                               const std::string& where);

std::vector<std::byte> encode_stream_frame(StreamFrameType type, std::span<const std::byte> payload);
std::vector<std::byte> encode_profile_frame(std::string_view profile_toml);
std::vector<std::byte> encode_camera_payload(const CameraFrame& frame);
std::vector<std::byte> encode_camera_frame(const CameraFrame& frame);  // untagged (a recording's)

// Nothing, with a counted kBadRecord warning naming `where`, when the payload is too short or
// its camera index is out of range (0–255 on the wire).
std::optional<CameraFrame> decode_camera_frame(std::span<const std::byte> payload, Diagnostics& diagnostics,
                                               const std::string& where);

// The header of a frame (version 2); its payload and, on the link, its tag follow.
std::array<std::byte, kStreamHeaderBytes> stream_frame_header(StreamFrameType type, std::size_t payload_bytes);

// Cuts the stream's bytes into frames, however the reads split them.
class RobotStreamReader {
 public:
  enum class Mode : std::uint8_t {
    kRecording,  // a recording's stream.bin: data frames of version 1 or 2, untagged
    kLink,       // a connection: version 2, the handshake's frames untagged, then every frame tagged
  };
  explicit RobotStreamReader(Mode mode = Mode::kRecording) : mode_(mode) {}
  void feed(std::span<const std::byte> bytes);
  // The next whole frame, or nothing until more bytes come. Throws ParseError (naming the
  // stream offset) on a header that is not ours — a TCP stream cannot resynchronise, so the
  // connection is dropped and made again — or a frame over kMaxStreamPayloadBytes.
  std::optional<StreamFrame> next();
  // On the link, once the handshake is done: every later frame has a tag after its payload.
  void expect_tags() { tagged_ = true; }
  std::size_t buffered_bytes() const { return buffer_.size() - read_at_; }

 private:
  Mode mode_;
  bool tagged_ = false;
  std::vector<std::byte> buffer_;
  std::size_t read_at_ = 0;
  std::uint64_t consumed_ = 0;  // stream offset of buffer_[read_at_]
};

}  // namespace terrascope
