#pragma once
// How fuzz_link_recording lays a recording out in one input: a 4-byte little-endian length,
// that many bytes of link.pcap, the rest stream.bin; the profile is fixed (make_link_seeds writes
// the seeds, fuzz_link_recording reads them).

#include <cstdint>
#include <span>

#include "core/link/robot_profile.hpp"

namespace terrascope::fuzz {

// An HDL-32E (the simulator's LiDAR) and one camera of 32 × 24 (small frames keep the inputs
// small); the geometry does not matter to the parsers.
inline RobotProfile link_recording_profile() {
  RobotProfile p;
  p.name = "fuzz";
  p.lidar_model = VelodyneModel::kHdl32e;
  CameraCalibration c;
  c.name = "front";
  c.width_px = 32;
  c.height_px = 24;
  c.K << 30.0, 0.0, 15.5, 0.0, 30.0, 11.5, 0.0, 0.0, 1.0;
  p.rig_imu.cameras.push_back(c);
  return p;
}

struct LinkRecordingInput {
  std::span<const std::byte> pcap, stream;
};

inline LinkRecordingInput split_link_recording_input(std::span<const std::byte> in) {
  if (in.size() < 4) return {in, {}};
  std::uint32_t n = 0;
  for (int i = 0; i < 4; ++i) n |= std::to_integer<std::uint32_t>(in[static_cast<std::size_t>(i)]) << (8 * i);
  const std::span<const std::byte> rest = in.subspan(4);
  if (n > rest.size()) n = static_cast<std::uint32_t>(rest.size());
  return {rest.first(n), rest.subspan(n)};
}

}  // namespace terrascope::fuzz
