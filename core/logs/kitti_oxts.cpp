#include "core/logs/kitti_oxts.hpp"

#include <cmath>

#include "core/base/error.hpp"
#include "core/base/text_parse.hpp"
#include "core/geometry/geodesy.hpp"

namespace terrascope {

OxtsRecord parse_oxts_line(std::string_view line, const std::string& where) {
  const auto values = parse_doubles(line);
  if (!values) throw ParseError(where + ": OXTS record has a token that is not a number");
  if (values->size() != kOxtsFieldCount) {
    throw ParseError(where + ": OXTS record has " + std::to_string(values->size()) + " fields, expected " +
                     std::to_string(kOxtsFieldCount));
  }
  const std::vector<double>& v = *values;
  for (int i = 0; i < kOxtsFieldCount; ++i) {
    if (!std::isfinite(v[static_cast<std::size_t>(i)])) {
      throw ParseError(where + ": OXTS field " + std::to_string(i + 1) + " is not finite");
    }
  }
  // Fields 26–30 (navstat, numsats, posmode, velmode, orimode) are whole numbers.
  auto as_int = [&](std::size_t i) {
    const std::optional<int> n = whole_int(v[i]);
    if (!n) throw ParseError(where + ": OXTS field " + std::to_string(i + 1) + " is not a whole number an int holds");
    return *n;
  };
  OxtsRecord r{v[0],  v[1],  v[2],  v[3],  v[4],  v[5],  v[6],  v[7],  v[8],  v[9],
               v[10], v[11], v[12], v[13], v[14], v[15], v[16], v[17], v[18], v[19],
               v[20], v[21], v[22], v[23], v[24], as_int(25), as_int(26), as_int(27), as_int(28), as_int(29)};
  if (std::abs(r.lat_deg) > 90.0 || std::abs(r.lon_deg) > 180.0) {
    throw ParseError(where + ": OXTS latitude/longitude out of range");
  }
  if (!on_earth(Geodetic{r.lat_deg, r.lon_deg, r.alt_m})) {
    throw ParseError(where + ": OXTS altitude " + std::to_string(r.alt_m) + " m is not on Earth (−12 km to 100 km)");
  }
  if (std::abs(r.roll_rad) > 7.0 || std::abs(r.pitch_rad) > 7.0 || std::abs(r.yaw_rad) > 7.0) {
    throw ParseError(where + ": OXTS attitude out of range (radians expected)");
  }
  return r;
}

NavSample to_nav_sample(const OxtsRecord& r, std::int64_t stamp_ns) {
  NavSample n;
  n.stamp_ns = stamp_ns;
  n.lat_deg = r.lat_deg;
  n.lon_deg = r.lon_deg;
  n.alt_m = r.alt_m;
  n.roll_rad = r.roll_rad;
  n.pitch_rad = r.pitch_rad;
  n.yaw_rad = r.yaw_rad;
  n.vel_north_mps = r.vn_mps;
  n.vel_east_mps = r.ve_mps;
  n.vel_up_mps = r.vu_mps;
  n.pos_accuracy_m = r.pos_accuracy_m;
  n.num_satellites = r.numsats;
  n.position_mode = r.posmode;
  return n;
}

}  // namespace terrascope
