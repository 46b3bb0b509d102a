#include "core/link/robot_stream.hpp"

#include <array>
#include <cmath>
#include <cstring>

#include "core/base/wire_bytes.hpp"

namespace terrascope {
namespace {

constexpr std::array<char, 4> kMagic = {'T', 'S', 'R', 'S'};
constexpr std::uint8_t kVersion = 2;  // 1: before the handshake (recordings still hold it)
constexpr std::size_t kCameraHeaderBytes = 16;

std::vector<std::byte> frame_of(StreamFrameType type, std::size_t payload_bytes) {
  std::vector<std::byte> out(kStreamHeaderBytes + payload_bytes);
  const auto header = stream_frame_header(type, payload_bytes);
  std::memcpy(out.data(), header.data(), header.size());
  return out;
}

bool handshake(std::uint8_t type) { return type >= static_cast<std::uint8_t>(StreamFrameType::kHello); }

}  // namespace

std::array<std::byte, kStreamHeaderBytes> stream_frame_header(StreamFrameType type, std::size_t payload_bytes) {
  std::array<std::byte, kStreamHeaderBytes> out{};
  std::memcpy(out.data(), kMagic.data(), kMagic.size());
  out[4] = std::byte{kVersion};
  out[5] = static_cast<std::byte>(type);
  wire::put(out.data() + 8, static_cast<std::uint32_t>(payload_bytes));
  return out;
}

std::vector<std::byte> encode_stream_frame(StreamFrameType type, std::span<const std::byte> payload) {
  std::vector<std::byte> out = frame_of(type, payload.size());
  std::memcpy(out.data() + kStreamHeaderBytes, payload.data(), payload.size());
  return out;
}

std::vector<std::byte> encode_profile_frame(std::string_view profile_toml) {
  std::vector<std::byte> out = frame_of(StreamFrameType::kProfile, profile_toml.size());
  std::memcpy(out.data() + kStreamHeaderBytes, profile_toml.data(), profile_toml.size());
  return out;
}

std::vector<std::byte> encode_camera_payload(const CameraFrame& frame) {
  std::vector<std::byte> out(kCameraHeaderBytes + frame.jpeg.size());
  std::byte* p = out.data();
  p[0] = static_cast<std::byte>(static_cast<std::uint8_t>(frame.camera_index));
  wire::put(p + 4, frame.sequence);
  wire::put(p + 8, frame.stamp_ns);
  if (!frame.jpeg.empty()) std::memcpy(p + kCameraHeaderBytes, frame.jpeg.data(), frame.jpeg.size());
  return out;
}

std::vector<std::byte> encode_camera_frame(const CameraFrame& frame) {
  return encode_stream_frame(StreamFrameType::kCameraJpeg, encode_camera_payload(frame));
}

std::vector<std::byte> encode_status_payload(const RobotStatus& r) {
  std::vector<std::byte> out(kStatusPayloadBytes);
  std::byte* p = out.data();
  const std::uint64_t counts[] = {r.accepted, r.malformed,     r.forged, r.replayed,
                                  r.out_of_order, r.stale, r.other_session, r.too_far_ahead};
  for (std::size_t i = 0; i < 8; ++i) wire::put(p + 8 * i, counts[i]);
  wire::put(p + 64, r.dead_man_stops);
  p[68] = static_cast<std::byte>((r.emergency_stopped ? 1U : 0U) | (r.driving ? 2U : 0U));
  wire::put(p + 72, r.speed_mps);
  return out;
}

std::vector<std::byte> encode_status_frame(const RobotStatus& r) {
  return encode_stream_frame(StreamFrameType::kStatus, encode_status_payload(r));
}

std::optional<RobotStatus> decode_robot_status(std::span<const std::byte> payload, Diagnostics& diagnostics,
                                               const std::string& where) {
  const bool v1 = payload.size() == kStatusV1PayloadBytes;
  if (payload.size() != kStatusPayloadBytes && !v1) {
    diagnostics.warn(WarningKind::kBadRecord, where + ": robot status of " + std::to_string(payload.size()) +
                                                  " bytes, not " + std::to_string(kStatusPayloadBytes));
    return std::nullopt;
  }
  RobotStatus r;
  std::uint64_t* counts[] = {&r.accepted, &r.malformed, &r.forged,        &r.replayed,
                             &r.out_of_order, &r.stale, &r.other_session, &r.too_far_ahead};
  const std::size_t n = v1 ? 6 : 8, rest = 8 * n;
  for (std::size_t i = 0; i < n; ++i) *counts[i] = wire::get<std::uint64_t>(payload.data() + 8 * i);
  r.dead_man_stops = wire::get<std::uint32_t>(payload.data() + rest);
  const auto flags = std::to_integer<std::uint8_t>(payload[rest + 4]);
  r.emergency_stopped = (flags & 1U) != 0;
  r.driving = (flags & 2U) != 0;
  r.speed_mps = wire::get<float>(payload.data() + rest + 8);
  if (!std::isfinite(r.speed_mps)) {
    diagnostics.warn(WarningKind::kBadRecord, where + ": robot status with a speed that is not finite (byte " +
                                                  std::to_string(rest + 8) + ")");
    return std::nullopt;
  }
  return r;
}

std::optional<CameraFrame> decode_camera_frame(std::span<const std::byte> payload, Diagnostics& diagnostics,
                                               const std::string& where) {
  if (payload.size() <= kCameraHeaderBytes) {
    diagnostics.warn(WarningKind::kBadRecord, where + ": camera frame of " + std::to_string(payload.size()) +
                                                  " bytes has no image after its 16-byte header");
    return std::nullopt;
  }
  CameraFrame f;
  f.camera_index = std::to_integer<int>(payload[0]);
  f.sequence = wire::get<std::uint32_t>(payload.data() + 4);
  f.stamp_ns = wire::get<std::int64_t>(payload.data() + 8);
  if (!wire::stamp_in_range(f.stamp_ns)) {
    diagnostics.warn(WarningKind::kBadRecord,
                     where + ": camera frame stamp " + std::to_string(f.stamp_ns) + " ns out of range (byte 8)");
    return std::nullopt;
  }
  f.jpeg.assign(payload.begin() + kCameraHeaderBytes, payload.end());
  return f;
}

void RobotStreamReader::feed(std::span<const std::byte> bytes) {
  if (read_at_ > 0 && read_at_ >= buffer_.size() / 2) {  // drop what was read, now and then
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(read_at_));
    read_at_ = 0;
  }
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
}

std::optional<StreamFrame> RobotStreamReader::next() {
  if (buffered_bytes() < kStreamHeaderBytes) return std::nullopt;
  const std::byte* h = buffer_.data() + read_at_;
  const std::string at = "robot stream, byte " + std::to_string(consumed_);
  if (std::memcmp(h, kMagic.data(), kMagic.size()) != 0) throw ParseError(at + ": not a frame header (no TSRS magic)");
  const auto version = std::to_integer<int>(h[4]);
  const bool link = mode_ == Mode::kLink;
  if (version != kVersion && (link || version != 1)) {
    throw ParseError(at + ": frame version " + std::to_string(version) + ", this reads " +
                     (link ? "2" : "1 and 2"));
  }
  const auto type = std::to_integer<std::uint8_t>(h[5]);
  if (type < static_cast<std::uint8_t>(StreamFrameType::kProfile) ||
      type > static_cast<std::uint8_t>(StreamFrameType::kAuth) || (!link && handshake(type))) {
    throw ParseError(at + ": unknown frame type " + std::to_string(type));
  }
  if (tagged_ && handshake(type)) throw ParseError(at + ": a handshake frame after the handshake");
  const auto length = wire::get<std::uint32_t>(h + 8);
  if (length > kMaxStreamPayloadBytes) {
    throw ParseError(at + ": a frame of " + std::to_string(length) + " bytes (at most " +
                     std::to_string(kMaxStreamPayloadBytes) + ")");
  }
  const std::size_t tag = tagged_ ? kStreamTagBytes : 0;
  if (buffered_bytes() < kStreamHeaderBytes + length + tag) return std::nullopt;
  StreamFrame frame;
  frame.type = static_cast<StreamFrameType>(type);
  std::memcpy(frame.header.data(), h, kStreamHeaderBytes);
  frame.payload.assign(h + kStreamHeaderBytes, h + kStreamHeaderBytes + length);
  if (tag != 0) std::memcpy(frame.tag.data(), h + kStreamHeaderBytes + length, tag);
  read_at_ += kStreamHeaderBytes + length + tag;
  consumed_ += kStreamHeaderBytes + length + tag;
  return frame;
}

}  // namespace terrascope
