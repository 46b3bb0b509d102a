#pragma once
// What the link's fuzz targets and their seeds share: a key, a robot, its session and the
// operator's, a clock, and a fixed stream transcript (the handshake's nonces are random on the
// link; fixed here, so that the seeds' tagged frames verify and the fuzzer reaches what follows).

#include <cstdint>
#include <string>
#include <vector>

#include "core/link/link_mac.hpp"
#include "core/link/stream_session.hpp"

namespace terrascope::fuzz {

inline constexpr std::int64_t kNow = 1'767'225'600'000'000'000;  // 2026-01-01, the seeds' stamps
inline constexpr std::uint64_t kRobotEpoch = 1'767'225'000'000'000;
inline constexpr std::uint64_t kOperatorEpoch = 1'767'225'100'000'000;
inline const std::string kRobot = "fuzz-robot";

inline std::vector<std::uint8_t> link_key() {
  const std::string text = "terrascope-fuzz-link-key";
  return {text.begin(), text.end()};
}
inline LinkMac operator_mac() { return LinkMac(link_key(), LinkDirection::kOperatorToRobot, kRobot); }
inline LinkMac robot_mac() { return LinkMac(link_key(), LinkDirection::kRobotToOperator, kRobot); }

inline StreamTranscript transcript() {
  StreamTranscript t;
  t.operator_epoch = kOperatorEpoch;
  t.robot_epoch = kRobotEpoch;
  for (std::size_t i = 0; i < kNonceBytes; ++i) {
    t.operator_nonce[i] = static_cast<std::byte>(i);
    t.robot_nonce[i] = static_cast<std::byte>(0xF0 + i);
  }
  return t;
}
// The robot's frames on a connection of that transcript.
inline StreamSealer stream_sealer() { return connection_frames(LinkKeys(link_key(), kRobot), transcript()); }

}  // namespace terrascope::fuzz
