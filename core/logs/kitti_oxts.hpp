#pragma once
// One record of KITTI's OXTS RT3003 GPS/IMU text files (oxts/data/*.txt, 30 fields; see
// oxts/dataformat.txt).

#include <string>
#include <string_view>

#include "core/geometry/nav_sample.hpp"

namespace terrascope {

struct OxtsRecord {
  double lat_deg, lon_deg, alt_m;
  double roll_rad, pitch_rad, yaw_rad;
  double vn_mps, ve_mps, vf_mps, vl_mps, vu_mps;
  double ax_mps2, ay_mps2, az_mps2, af_mps2, al_mps2, au_mps2;
  double wx_radps, wy_radps, wz_radps, wf_radps, wl_radps, wu_radps;
  double pos_accuracy_m, vel_accuracy_mps;
  int navstat, numsats, posmode, velmode, orimode;
};

inline constexpr int kOxtsFieldCount = 30;

// Parses one line; throws ParseError naming `where` (file:line) and the offending field when
// it does not hold 30 numbers, or holds a non-finite or out-of-range position or attitude.
OxtsRecord parse_oxts_line(std::string_view line, const std::string& where);

NavSample to_nav_sample(const OxtsRecord& r, std::int64_t stamp_ns);

}  // namespace terrascope
