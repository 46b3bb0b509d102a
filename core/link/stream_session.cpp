#include "core/link/stream_session.hpp"

#include <algorithm>
#include <cstring>
#include <string>

#include <openssl/rand.h>

#include "core/base/error.hpp"
#include "core/base/wire_bytes.hpp"
#include "core/link/link_key.hpp"

namespace terrascope {
namespace {

constexpr std::size_t kHelloBytes = 8 + kNonceBytes;
constexpr std::size_t kWelcomeFixedBytes = 8 + kNonceBytes + 1 + kLinkTagBytes;  // + the name
constexpr std::size_t kMaxRobotNameBytes = 255;

void expect(const StreamFrame& frame, StreamFrameType type, std::size_t bytes, const char* what) {
  if (frame.type != type || frame.payload.size() != bytes) {
    throw ParseError(std::string("robot stream handshake: expected the ") + what + " (" + std::to_string(bytes) +
                     " bytes), got a frame of type " + std::to_string(static_cast<int>(frame.type)) + " and " +
                     std::to_string(frame.payload.size()) + " bytes");
  }
}

}  // namespace

StreamSealer connection_frames(const LinkKeys& keys, const StreamTranscript& t) {
  const auto material = t.bytes();
  return StreamSealer(keys.robot_to_operator.session("stream", material));
}

Nonce make_nonce() {
  Nonce n{};
  if (RAND_bytes(reinterpret_cast<unsigned char*>(n.data()), static_cast<int>(n.size())) != 1) {
    throw Error("no random bytes for a nonce");
  }
  return n;
}

std::array<std::byte, 48> StreamTranscript::bytes() const {
  std::array<std::byte, 48> out{};
  wire::put(out.data(), operator_epoch);
  std::memcpy(out.data() + 8, operator_nonce.data(), kNonceBytes);
  wire::put(out.data() + 24, robot_epoch);
  std::memcpy(out.data() + 32, robot_nonce.data(), kNonceBytes);
  return out;
}

std::vector<std::byte> StreamSealer::seal(StreamFrameType type, std::span<const std::byte> payload) {
  const auto header = stream_frame_header(type, payload.size());
  std::array<std::byte, 8> place{};
  wire::put(place.data(), ++counter_);
  const LinkTag tag = mac_.tag({place, header, payload});
  std::vector<std::byte> out(header.size() + payload.size() + tag.size());
  std::memcpy(out.data(), header.data(), header.size());
  if (!payload.empty()) std::memcpy(out.data() + header.size(), payload.data(), payload.size());
  std::memcpy(out.data() + header.size() + payload.size(), tag.data(), tag.size());
  return out;
}

void StreamSealer::open(const StreamFrame& frame) {
  std::array<std::byte, 8> place{};
  wire::put(place.data(), counter_ + 1);
  if (!mac_.verify({place, frame.header, frame.payload}, frame.tag)) {
    throw AuthError("robot stream: frame " + std::to_string(counter_ + 1) +
                    " of the connection does not carry the robot's tag (forged, altered or out of place)");
  }
  ++counter_;
}

OperatorHandshake::OperatorHandshake(std::span<const std::uint8_t> link_key, std::string robot_name,
                                     std::uint64_t operator_epoch)
    : link_key_(link_key.begin(), link_key.end()), robot_name_(std::move(robot_name)) {
  if (link_key_.size() < kMinLinkKeyBytes) throw ConfigError("robot stream: the link key is too short");
  transcript_.operator_epoch = operator_epoch;
  transcript_.operator_nonce = make_nonce();
}

std::vector<std::byte> OperatorHandshake::hello() const {
  std::array<std::byte, kHelloBytes> p{};
  wire::put(p.data(), transcript_.operator_epoch);
  std::memcpy(p.data() + 8, transcript_.operator_nonce.data(), kNonceBytes);
  return encode_stream_frame(StreamFrameType::kHello, p);
}

std::vector<std::byte> OperatorHandshake::on_welcome(const StreamFrame& frame) {
  const std::vector<std::byte>& p = frame.payload;
  if (frame.type != StreamFrameType::kWelcome || p.size() < kWelcomeFixedBytes ||
      p.size() != kWelcomeFixedBytes + std::to_integer<std::size_t>(p[8 + kNonceBytes])) {
    throw ParseError("robot stream handshake: expected the robot's welcome, got a frame of type " +
                     std::to_string(static_cast<int>(frame.type)) + " and " + std::to_string(p.size()) + " bytes");
  }
  transcript_.robot_epoch = wire::get<std::uint64_t>(p.data());
  std::memcpy(transcript_.robot_nonce.data(), p.data() + 8, kNonceBytes);
  const std::size_t name_bytes = std::to_integer<std::size_t>(p[8 + kNonceBytes]);
  const std::string name(reinterpret_cast<const char*>(p.data() + 8 + kNonceBytes + 1), name_bytes);
  if (name.empty()) throw ParseError("robot stream handshake: the robot's welcome names no robot");
  LinkKeys keys(link_key_, name);
  const auto t = transcript_.bytes();
  const auto tag = std::span(p).subspan(p.size() - kLinkTagBytes);
  if (!keys.robot_to_operator.verify({as_bytes_of("welcome"), t}, tag)) {
    throw AuthError("robot stream: the welcome of \"" + name +
                    "\" does not prove the link key (another key, or not a robot of this operator)");
  }
  if (!robot_name_.empty() && name != robot_name_) {
    throw AuthError("robot stream: the robot there is \"" + name + "\", the profile's is \"" + robot_name_ + "\"");
  }
  robot_name_ = name;
  const LinkTag auth = keys.operator_to_robot.tag({as_bytes_of("auth"), t});
  keys_.emplace(std::move(keys));
  return encode_stream_frame(StreamFrameType::kAuth, std::as_bytes(std::span(auth)));
}

const LinkKeys& OperatorHandshake::keys() const {
  if (!keys_) throw Error("robot stream: no welcome yet");
  return *keys_;
}

StreamSealer OperatorHandshake::robot_frames() const { return connection_frames(keys(), transcript_); }

RobotHandshake::RobotHandshake(const LinkKeys& keys, std::uint64_t robot_epoch) : keys_(&keys) {
  transcript_.robot_epoch = robot_epoch;
  transcript_.robot_nonce = make_nonce();
}

std::vector<std::byte> RobotHandshake::on_hello(const StreamFrame& frame) {
  expect(frame, StreamFrameType::kHello, kHelloBytes, "operator's hello");
  transcript_.operator_epoch = wire::get<std::uint64_t>(frame.payload.data());
  std::memcpy(transcript_.operator_nonce.data(), frame.payload.data() + 8, kNonceBytes);
  greeted_ = true;
  const auto t = transcript_.bytes();
  const LinkTag tag = keys_->robot_to_operator.tag({as_bytes_of("welcome"), t});
  const std::string& name = keys_->robot_to_operator.robot();
  const std::size_t name_bytes = std::min(name.size(), kMaxRobotNameBytes);
  std::vector<std::byte> p(kWelcomeFixedBytes + name_bytes);
  wire::put(p.data(), transcript_.robot_epoch);
  std::memcpy(p.data() + 8, transcript_.robot_nonce.data(), kNonceBytes);
  p[8 + kNonceBytes] = static_cast<std::byte>(name_bytes);
  std::memcpy(p.data() + 8 + kNonceBytes + 1, name.data(), name_bytes);
  std::memcpy(p.data() + p.size() - kLinkTagBytes, tag.data(), tag.size());
  return encode_stream_frame(StreamFrameType::kWelcome, p);
}

void RobotHandshake::on_auth(const StreamFrame& frame) {
  if (!greeted_) throw ParseError("robot stream handshake: an auth before the hello");
  expect(frame, StreamFrameType::kAuth, kLinkTagBytes, "operator's auth");
  const auto t = transcript_.bytes();
  if (!keys_->operator_to_robot.verify({as_bytes_of("auth"), t}, frame.payload)) {
    throw AuthError("robot stream: the operator's auth does not prove the link key");
  }
  authenticated_ = true;
}

StreamSealer RobotHandshake::robot_frames() const {
  if (!authenticated_) throw Error("robot stream: the operator is not authenticated");
  return connection_frames(*keys_, transcript_);
}

}  // namespace terrascope
