// Fuzz target: arbitrary bytes as what reaches the link's authentication — sealed datagrams at
// the DatagramGates of the robot's UDP streams (in session: the seeds' epoch), and handshake
// frames at both ends of a stream connection. The input is a list of [u16 length][bytes]
// datagrams, also taken whole as one stream of frames. Every datagram gets exactly one verdict;
// what is accepted is the datagram less its seal, and never accepted twice; a handshake frame is
// answered or refused with a ParseError or an AuthError, never anything else.
#include <cstdlib>
#include <cstring>
#include <span>
#include <vector>

#include "core/base/error.hpp"
#include "core/link/datagram_seal.hpp"
#include "core/link/robot_stream.hpp"
#include "core/link/stream_session.hpp"
#include "tests/fuzz/link_session_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace terrascope;
  const auto bytes = std::as_bytes(std::span(data, size));
  DatagramGate lidar(fuzz::robot_mac(), SealedStream::kLidar), nav(fuzz::robot_mac(), SealedStream::kNav);
  lidar.set_epoch(fuzz::kRobotEpoch);
  nav.set_epoch(fuzz::kRobotEpoch);
  std::size_t datagrams = 0;
  for (std::size_t at = 0; at + 2 <= size;) {
    std::uint16_t n = 0;
    std::memcpy(&n, data + at, 2);
    at += 2;
    const std::size_t take = std::min<std::size_t>(n, size - at);
    const auto d = bytes.subspan(at, take);
    at += take;
    for (DatagramGate* gate : {&lidar, &nav}) {
      DatagramVerdict verdict{};
      const auto message = gate->open(d, verdict);
      if (message.has_value() != (verdict == DatagramVerdict::kAccepted)) std::abort();
      if (message && (message->size() + kDatagramSealBytes != d.size() || message->data() != d.data())) std::abort();
      if (message) {  // the same datagram again is a replay
        DatagramVerdict again{};
        if (gate->open(d, again) || again != DatagramVerdict::kReplayed) std::abort();
        ++datagrams;
      }
      ++datagrams;
    }
  }
  if (lidar.counts().accepted + lidar.counts().refused() + nav.counts().accepted + nav.counts().refused() != datagrams) {
    std::abort();
  }
  // The whole input as the frames of a connection's handshake, at both ends.
  const LinkKeys keys(fuzz::link_key(), fuzz::kRobot);
  RobotStreamReader reader(RobotStreamReader::Mode::kLink);
  OperatorHandshake station(fuzz::link_key(), "", fuzz::kOperatorEpoch);
  RobotHandshake robot(keys, fuzz::kRobotEpoch);
  try {
    reader.feed(bytes);
    while (auto frame = reader.next()) {
      try {
        if (frame->type == StreamFrameType::kWelcome) {
          (void)station.on_welcome(*frame);
          std::abort();  // the welcome's tag covers this station's random nonce: it cannot verify
        } else if (frame->type == StreamFrameType::kHello) {
          if (robot.on_hello(*frame).empty()) std::abort();
        } else {
          robot.on_auth(*frame);
          std::abort();  // nor can an auth over this robot's random nonce
        }
      } catch (const ParseError&) {
      } catch (const AuthError&) {
      }
    }
  } catch (const ParseError&) {
  }
  return 0;
}
