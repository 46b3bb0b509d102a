#pragma once
// The robot link's navigation datagram (docs/robot-link.md): one GPS/IMU solution — position,
// attitude, velocity and their standard deviations — with a sequence number, 112 bytes,
// little-endian, one UDP datagram each (port 8310 by default). The robot sends it at its
// solution rate (the simulator: 100 Hz).

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "core/base/error.hpp"
#include "core/geometry/nav_sample.hpp"

namespace terrascope {

inline constexpr std::size_t kNavDatagramBytes = 112;

struct NavDatagram {
  std::uint64_t sequence = 0;  // increases by one per solution: a gap is a lost datagram
  NavSample sample;            // pos_accuracy_m is the horizontal standard deviation
  std::array<float, 3> position_sigma_m{};    // north, east, up
  std::array<float, 3> attitude_sigma_rad{};  // roll, pitch, yaw
};

std::array<std::byte, kNavDatagramBytes> encode_nav_datagram(const NavDatagram& nav);

// Checks length, magic, version and every field (finite, latitude within ±90°, longitude
// within ±180°, standard deviations ≥ 0). Nothing, with a counted kBadRecord warning that names
// `where` and the field, when any is wrong.
std::optional<NavDatagram> decode_nav_datagram(std::span<const std::byte> bytes, Diagnostics& diagnostics,
                                               const std::string& where);

}  // namespace terrascope
