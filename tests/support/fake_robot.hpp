#pragma once
// Tests that play the robot on a stream connection: its end of the handshake (the operator's
// hello, the robot's welcome, the operator's auth), after which the frames it sends are sealed.

#include <chrono>
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <optional>
#include <stdexcept>
#include <vector>

#include "core/base/timestamp.hpp"
#include "core/link/datagram_seal.hpp"
#include "core/link/robot_profile.hpp"
#include "core/link/robot_stream.hpp"
#include "core/link/stream_session.hpp"
#include "core/link/tcp_socket.hpp"
#include "core/link/udp_socket.hpp"

namespace terrascope::test {

// The next frame the operator sends, waiting at most `timeout`; throws when none comes.
inline StreamFrame next_frame(TcpConnection& c, RobotStreamReader& reader, std::chrono::milliseconds timeout) {
  std::vector<std::byte> buffer(4096);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (std::optional<StreamFrame> f = reader.next()) return *f;
    const std::optional<std::size_t> n = c.read(buffer, std::chrono::milliseconds(50));
    if (!n) throw std::runtime_error("the operator closed the connection");
    reader.feed(std::span(buffer).first(*n));
  }
  throw std::runtime_error("no frame from the operator in time");
}

// Answers the operator's handshake as a robot with these keys and epoch; the robot's sealer.
inline StreamSealer accept_operator(TcpConnection& c, const LinkKeys& keys, std::uint64_t epoch) {
  RobotStreamReader reader(RobotStreamReader::Mode::kLink);
  RobotHandshake handshake(keys, epoch);
  c.write_all(handshake.on_hello(next_frame(c, reader, std::chrono::seconds(5))), std::chrono::seconds(1));
  handshake.on_auth(next_frame(c, reader, std::chrono::seconds(5)));
  return handshake.robot_frames();
}

}  // namespace terrascope::test

namespace terrascope::test {

// A robot played by a test: its stream's listener, which answers one operator's handshake and
// sends its profile; and its UDP sender, which seals what it sends with the robot's key, epoch
// and counters (or not, or wrongly, as the attack wants).
struct FakeRobot {
  LinkKeys keys;
  std::uint64_t epoch;
  LinkPorts ports;
  TcpListener listener;
  UdpSocket udp{Endpoint{"127.0.0.1", 0}};
  std::array<std::uint64_t, 5> counters{};

  FakeRobot(const std::vector<std::uint8_t>& key, const std::string& name, std::uint64_t robot_epoch, LinkPorts p)
      : keys(key, name), epoch(robot_epoch), ports(p), listener(Endpoint{"127.0.0.1", p.stream}) {}

  // The sealed datagram this robot would send next on `stream`.
  std::vector<std::byte> sealed(SealedStream stream, std::span<const std::byte> message) {
    return seal_datagram(keys.robot_to_operator, stream, epoch, ++counters.at(static_cast<std::size_t>(stream)), message);
  }
  void send(std::uint16_t port, std::span<const std::byte> datagram) { udp.send_to(Endpoint{"127.0.0.1", port}, datagram); }
};

}  // namespace terrascope::test
