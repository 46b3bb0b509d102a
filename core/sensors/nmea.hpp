#pragma once
// NMEA 0183 $GPRMC ("recommended minimum") sentences: the GPS time, position, speed and course
// that a Velodyne echoes in its position packets (port 8308) and that GPS receivers print.

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>

#include "core/base/error.hpp"

namespace terrascope {

struct RmcFix {
  static constexpr double kNone = std::numeric_limits<double>::quiet_NaN();

  std::int64_t utc_ns = 0;    // time of the fix, ns since the Unix epoch (UTC)
  bool valid = false;         // status A (valid) rather than V (void: no fix or a receiver warning)
  double lat_deg = kNone;     // WGS84, north positive; NaN when the receiver gave none (status V only)
  double lon_deg = kNone;     // WGS84, east positive; NaN when the receiver gave none (status V only)
  double speed_mps = kNone;   // speed over ground; NaN when the field is empty
  double course_deg = kNone;  // track over ground, degrees clockwise from true north; NaN when empty
};

// XOR of the characters of `body`: the text between '$' and '*' of a sentence.
std::uint8_t nmea_checksum(std::string_view body);

// Parses one "$GPRMC,…*hh" sentence (also "$GNRMC"); trailing CR, LF, blanks and NUL padding
// are ignored. The checksum is required and verified. Nothing when the sentence is unusable,
// with a counted warning in `diag` (kBadChecksum, or kBadRecord naming the field and why)
// that starts with `where`.
std::optional<RmcFix> parse_gprmc(std::string_view sentence, Diagnostics& diag, std::string_view where);

// The sentence for `fix`, checksum and CR LF included: time to 0.01 s, minutes of arc to 1e-7,
// speed in knots to 0.001, course to 0.1°; NaN fields are left empty. The date must fall in
// 1980–2079, the years a two-digit NMEA year names.
std::string format_gprmc(const RmcFix& fix);

}  // namespace terrascope
