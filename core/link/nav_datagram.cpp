#include "core/link/nav_datagram.hpp"

#include <cmath>
#include <cstring>

#include "core/base/wire_bytes.hpp"
#include "core/geometry/geodesy.hpp"

namespace terrascope {
namespace {

constexpr std::array<char, 4> kMagic = {'T', 'S', 'N', 'V'};
constexpr std::uint8_t kVersion = 1;

}  // namespace

std::array<std::byte, kNavDatagramBytes> encode_nav_datagram(const NavDatagram& nav) {
  std::array<std::byte, kNavDatagramBytes> out{};
  std::byte* p = out.data();
  std::memcpy(p, kMagic.data(), kMagic.size());
  p[4] = std::byte{kVersion};
  p[5] = static_cast<std::byte>(static_cast<std::uint8_t>(nav.sample.position_mode));
  p[6] = static_cast<std::byte>(static_cast<std::uint8_t>(nav.sample.num_satellites));
  const NavSample& s = nav.sample;
  wire::put(p + 8, nav.sequence);
  wire::put(p + 16, s.stamp_ns);
  wire::put(p + 24, s.lat_deg);
  wire::put(p + 32, s.lon_deg);
  wire::put(p + 40, s.alt_m);
  wire::put(p + 48, s.roll_rad);
  wire::put(p + 56, s.pitch_rad);
  wire::put(p + 64, s.yaw_rad);
  wire::put(p + 72, static_cast<float>(s.vel_north_mps));
  wire::put(p + 76, static_cast<float>(s.vel_east_mps));
  wire::put(p + 80, static_cast<float>(s.vel_up_mps));
  for (std::size_t i = 0; i < 3; ++i) {
    wire::put(p + 84 + 4 * i, nav.position_sigma_m[i]);
    wire::put(p + 96 + 4 * i, nav.attitude_sigma_rad[i]);
  }
  return out;
}

std::optional<NavDatagram> decode_nav_datagram(std::span<const std::byte> bytes, Diagnostics& diagnostics,
                                               const std::string& where) {
  auto bad = [&](const std::string& why) {
    diagnostics.warn(WarningKind::kBadRecord, where + ": navigation datagram: " + why);
    return std::nullopt;
  };
  if (bytes.size() != kNavDatagramBytes) {
    return bad(std::to_string(bytes.size()) + " bytes, not " + std::to_string(kNavDatagramBytes));
  }
  const std::byte* p = bytes.data();
  if (std::memcmp(p, kMagic.data(), kMagic.size()) != 0) return bad("no TSNV magic at byte 0");
  if (p[4] != std::byte{kVersion}) return bad("version " + std::to_string(std::to_integer<int>(p[4])) + " at byte 4");
  NavDatagram nav;
  NavSample& s = nav.sample;
  s.position_mode = std::to_integer<int>(p[5]);
  s.num_satellites = std::to_integer<int>(p[6]);
  nav.sequence = wire::get<std::uint64_t>(p + 8);
  s.stamp_ns = wire::get<std::int64_t>(p + 16);
  s.lat_deg = wire::get<double>(p + 24);
  s.lon_deg = wire::get<double>(p + 32);
  s.alt_m = wire::get<double>(p + 40);
  s.roll_rad = wire::get<double>(p + 48);
  s.pitch_rad = wire::get<double>(p + 56);
  s.yaw_rad = wire::get<double>(p + 64);
  s.vel_north_mps = wire::get<float>(p + 72);
  s.vel_east_mps = wire::get<float>(p + 76);
  s.vel_up_mps = wire::get<float>(p + 80);
  for (std::size_t i = 0; i < 3; ++i) {
    nav.position_sigma_m[i] = wire::get<float>(p + 84 + 4 * i);
    nav.attitude_sigma_rad[i] = wire::get<float>(p + 96 + 4 * i);
  }
  if (!wire::stamp_in_range(s.stamp_ns)) return bad("stamp " + std::to_string(s.stamp_ns) + " ns out of range at byte 16");
  if (!(std::abs(s.lat_deg) <= 90.0)) return bad("latitude not within ±90° at byte 24");
  if (!(std::abs(s.lon_deg) <= 180.0)) return bad("longitude not within ±180° at byte 32");
  if (!on_earth(Geodetic{s.lat_deg, s.lon_deg, s.alt_m})) return bad("altitude not on Earth (−12 km to 100 km) at byte 40");
  for (const double a : {s.roll_rad, s.pitch_rad, s.yaw_rad}) {
    if (!(std::abs(a) <= 100.0)) return bad("attitude not a finite angle at bytes 48–71");
  }
  for (const double v : {s.vel_north_mps, s.vel_east_mps, s.vel_up_mps}) {
    if (!std::isfinite(v)) return bad("velocity not finite at bytes 72–83");
  }
  for (std::size_t i = 0; i < 3; ++i) {
    if (!(nav.position_sigma_m[i] >= 0.0F) || !std::isfinite(nav.position_sigma_m[i]) ||
        !(nav.attitude_sigma_rad[i] >= 0.0F) || !std::isfinite(nav.attitude_sigma_rad[i])) {
      return bad("a standard deviation negative or not finite at bytes 84–107");
    }
  }
  s.pos_accuracy_m = std::hypot(nav.position_sigma_m[0], nav.position_sigma_m[1]);
  return nav;
}

}  // namespace terrascope
