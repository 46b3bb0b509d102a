#pragma once
// The handshake that opens an authenticated robot stream, and the sealing of its frames
// (docs/link-security.md). On each connection:
//   operator → robot  hello    its epoch and a fresh 16-byte nonce
//   robot → operator  welcome  its epoch, a fresh nonce, its name, and a tag (robot → operator key) over all
//   operator → robot  auth     a tag (operator → robot key) over the same
// Each end has then shown it holds the link key, on this connection (the other end's fresh
// nonce is in what it signed), for this robot. Every later frame the robot sends carries a tag
// under the connection's own key (derived from both nonces and epochs) over its place in the
// stream, its header and its payload: nothing can be replayed from another connection, cut
// out, reordered or changed.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/link/link_mac.hpp"
#include "core/link/robot_stream.hpp"

namespace terrascope {

inline constexpr std::size_t kNonceBytes = 16;
using Nonce = std::array<std::byte, kNonceBytes>;
Nonce make_nonce();  // OpenSSL's generator

// What both ends chose: the tags of the handshake cover it, the connection's key is derived from it.
struct StreamTranscript {
  std::uint64_t operator_epoch = 0;
  Nonce operator_nonce{};
  std::uint64_t robot_epoch = 0;
  Nonce robot_nonce{};
  std::array<std::byte, 48> bytes() const;
};

// The frames of one direction of one authenticated connection, each with its tag; the place of
// a frame in the stream (from 1) is in its tag, not on the wire.
class StreamSealer {
 public:
  explicit StreamSealer(LinkMac connection_key) : mac_(std::move(connection_key)) {}
  std::vector<std::byte> seal(StreamFrameType type, std::span<const std::byte> payload);
  // AuthError naming the frame's place when its tag does not verify.
  void open(const StreamFrame& frame);
  std::uint64_t frames() const { return counter_; }

 private:
  LinkMac mac_;
  std::uint64_t counter_ = 0;
};

struct LinkKeys;
// The robot's frames on the connection of this transcript, under its own key (both ends derive it).
StreamSealer connection_frames(const LinkKeys& keys, const StreamTranscript& transcript);

// The keys of both directions of one robot, from the link key.
struct LinkKeys {
  LinkMac robot_to_operator;
  LinkMac operator_to_robot;
  LinkKeys(std::span<const std::uint8_t> link_key, std::string_view robot_name)
      : robot_to_operator(link_key, LinkDirection::kRobotToOperator, robot_name),
        operator_to_robot(link_key, LinkDirection::kOperatorToRobot, robot_name) {}
};

class OperatorHandshake {
 public:
  // `robot_name`: the robot the operator's profile names; empty: whichever robot proves the key
  // (its name is then the welcome's, and pinned from there on).
  OperatorHandshake(std::span<const std::uint8_t> link_key, std::string robot_name, std::uint64_t operator_epoch);
  std::vector<std::byte> hello() const;  // the first frame to send
  // Checks the robot's welcome; the auth frame to send back. ParseError when it is not a
  // welcome, AuthError when it does not prove the key, or names another robot than the profile.
  std::vector<std::byte> on_welcome(const StreamFrame& frame);
  const StreamTranscript& transcript() const { return transcript_; }
  const std::string& robot_name() const { return robot_name_; }
  // The robot's keys and its frames on this connection (after on_welcome).
  const LinkKeys& keys() const;
  StreamSealer robot_frames() const;

 private:
  std::vector<std::uint8_t> link_key_;
  std::string robot_name_;
  StreamTranscript transcript_;
  std::optional<LinkKeys> keys_;
};

class RobotHandshake {
 public:
  RobotHandshake(const LinkKeys& keys, std::uint64_t robot_epoch);  // `keys` must outlive it
  // The operator's hello; the welcome frame to send. ParseError when it is not a hello.
  std::vector<std::byte> on_hello(const StreamFrame& frame);
  // The operator's auth: AuthError when it does not prove the key, ParseError when it is not one.
  void on_auth(const StreamFrame& frame);
  const StreamTranscript& transcript() const { return transcript_; }
  // The frames this robot sends on this connection (after on_auth).
  StreamSealer robot_frames() const;

 private:
  const LinkKeys* keys_;  // outlives the handshake
  StreamTranscript transcript_;
  bool greeted_ = false, authenticated_ = false;
};

}  // namespace terrascope
