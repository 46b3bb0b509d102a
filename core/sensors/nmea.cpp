#include "core/sensors/nmea.hpp"

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

namespace terrascope {
namespace {

constexpr double kMetresPerSecondPerKnot = 1852.0 / 3600.0;
constexpr std::int64_t kNsPerSecond = 1'000'000'000;
constexpr std::int64_t kSecondsPerDay = 86'400;
constexpr std::size_t kMinFields = 10;  // address … date; magnetic variation and mode are optional
constexpr std::size_t kMaxFields = 14;

enum Field : std::size_t { kAddress, kTime, kStatus, kLat, kNorthSouth, kLon, kEastWest, kSpeed, kCourse, kDate };

bool is_digit(char c) { return c >= '0' && c <= '9'; }

std::optional<int> read_digits(std::string_view s) {
  if (s.empty()) return std::nullopt;
  int v = 0;
  for (const char c : s) {
    if (!is_digit(c)) return std::nullopt;
    v = v * 10 + (c - '0');
  }
  return v;
}

// A plain decimal "123.456" (digits, at most one point, no sign, no exponent).
std::optional<double> read_decimal(std::string_view s) {
  if (s.empty() || s.find_first_not_of("0123456789.") != std::string_view::npos) return std::nullopt;
  if (s.find('.') != s.rfind('.')) return std::nullopt;
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return v;
}

std::optional<int> hex_digit(char c) {
  if (is_digit(c)) return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return std::nullopt;
}

std::string_view strip_trailing(std::string_view s) {
  while (!s.empty() && (s.back() == '\0' || s.back() == '\r' || s.back() == '\n' || s.back() == ' ')) {
    s.remove_suffix(1);
  }
  return s;
}

std::vector<std::string_view> split_fields(std::string_view body) {
  std::vector<std::string_view> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = body.find(',', start);
    fields.push_back(body.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

// The body between '$' and '*' when the checksum matches.
std::optional<std::string_view> checked_body(std::string_view s, std::string& reason, bool& bad_checksum) {
  if (s.empty() || s.front() != '$') {
    reason = "does not start with '$'";
    return std::nullopt;
  }
  const std::size_t star = s.find('*');
  if (star == std::string_view::npos || star + 3 != s.size()) {
    reason = "no '*hh' checksum at the end";
    return std::nullopt;
  }
  const auto hi = hex_digit(s[star + 1]);
  const auto lo = hex_digit(s[star + 2]);
  if (!hi || !lo) {
    reason = "checksum '" + std::string(s.substr(star)) + "' is not two hex digits";
    return std::nullopt;
  }
  const std::string_view body = s.substr(1, star - 1);
  const int computed = nmea_checksum(body);
  if (*hi * 16 + *lo != computed) {
    bad_checksum = true;
    char buf[64];
    std::snprintf(buf, sizeof buf, "checksum *%c%c does not match the computed *%02X", s[star + 1], s[star + 2],
                  static_cast<unsigned>(computed));
    reason = buf;
    return std::nullopt;
  }
  return body;
}

// "hhmmss[.fff]" as ns since midnight.
std::optional<std::int64_t> parse_time_of_day(std::string_view s) {
  const std::size_t dot = s.find('.');
  if (dot == std::string_view::npos ? s.size() != 6 : dot != 6) return std::nullopt;
  const auto hh = read_digits(s.substr(0, 2));
  const auto mm = read_digits(s.substr(2, 2));
  const auto ss = read_digits(s.substr(4, 2));
  if (!hh || !mm || !ss || *hh > 23 || *mm > 59 || *ss > 60) return std::nullopt;
  std::int64_t fraction_ns = 0;
  if (dot != std::string_view::npos) {
    const std::string_view frac = s.substr(dot + 1);
    if (frac.empty() || frac.size() > 9 || !read_digits(frac)) return std::nullopt;
    std::int64_t scale = 100'000'000;
    for (const char c : frac) {
      fraction_ns += (c - '0') * scale;
      scale /= 10;
    }
  }
  return (std::int64_t{*hh} * 3600 + std::int64_t{*mm} * 60 + *ss) * kNsPerSecond + fraction_ns;
}

// "ddmmyy" as days since the Unix epoch; two-digit years 80–99 are 1980–1999, 00–79 are 2000–2079.
std::optional<std::int64_t> parse_date_days(std::string_view s) {
  if (s.size() != 6) return std::nullopt;
  const auto dd = read_digits(s.substr(0, 2));
  const auto mo = read_digits(s.substr(2, 2));
  const auto yy = read_digits(s.substr(4, 2));
  if (!dd || !mo || !yy) return std::nullopt;
  const std::chrono::year_month_day ymd{std::chrono::year{*yy >= 80 ? 1900 + *yy : 2000 + *yy},
                                        std::chrono::month{static_cast<unsigned>(*mo)},
                                        std::chrono::day{static_cast<unsigned>(*dd)}};
  if (!ymd.ok()) return std::nullopt;
  return std::int64_t{std::chrono::sys_days{ymd}.time_since_epoch().count()};
}

// "ddmm.mmmm" (degree_digits = 2) or "dddmm.mmmm" (3) with its hemisphere letter.
std::optional<double> parse_angle(std::string_view value, std::string_view hemisphere, std::size_t degree_digits,
                                  char positive, char negative, int max_deg) {
  const std::size_t dot = value.find('.');
  const std::size_t int_digits = dot == std::string_view::npos ? value.size() : dot;
  if (int_digits != degree_digits + 2 || hemisphere.size() != 1) return std::nullopt;
  if (hemisphere[0] != positive && hemisphere[0] != negative) return std::nullopt;
  const auto degrees = read_digits(value.substr(0, degree_digits));
  const auto minutes = read_decimal(value.substr(degree_digits));
  if (!degrees || !minutes || *minutes >= 60.0) return std::nullopt;
  const double angle = *degrees + *minutes / 60.0;
  if (angle > max_deg) return std::nullopt;
  return hemisphere[0] == positive ? angle : -angle;
}

// Latitude or longitude fields: both empty is "no position", allowed only when status is V.
bool parse_position_field(std::string_view value, std::string_view hemisphere, bool is_lat, bool valid, double& out,
                          std::string& reason) {
  const char* what = is_lat ? "latitude" : "longitude";
  if (value.empty() && hemisphere.empty()) {
    if (valid) reason = std::string("status A without a ") + what;
    return !valid;
  }
  const auto angle =
      is_lat ? parse_angle(value, hemisphere, 2, 'N', 'S', 90) : parse_angle(value, hemisphere, 3, 'E', 'W', 180);
  if (!angle) {
    reason = std::string(what) + " '" + std::string(value) + "," + std::string(hemisphere) + "' is not valid";
    return false;
  }
  out = *angle;
  return true;
}

// Speed or course: empty is NaN, otherwise a non-negative decimal no larger than `max`.
bool parse_optional_decimal(std::string_view value, const char* what, double max, double& out, std::string& reason) {
  if (value.empty()) return true;
  const auto v = read_decimal(value);
  if (!v || *v > max) {
    reason = std::string(what) + " '" + std::string(value) + "' is not valid";
    return false;
  }
  out = *v;
  return true;
}

std::optional<RmcFix> parse_fields(const std::vector<std::string_view>& f, std::string& reason) {
  RmcFix fix;
  const auto time_ns = parse_time_of_day(f[kTime]);
  if (!time_ns) {
    reason = "UTC time '" + std::string(f[kTime]) + "' is not hhmmss[.ss]";
    return std::nullopt;
  }
  const auto days = parse_date_days(f[kDate]);
  if (!days) {
    reason = "date '" + std::string(f[kDate]) + "' is not a valid ddmmyy";
    return std::nullopt;
  }
  fix.utc_ns = *days * kSecondsPerDay * kNsPerSecond + *time_ns;
  if (f[kStatus] != "A" && f[kStatus] != "V") {
    reason = "status '" + std::string(f[kStatus]) + "' is neither A nor V";
    return std::nullopt;
  }
  fix.valid = f[kStatus] == "A";
  if (!parse_position_field(f[kLat], f[kNorthSouth], true, fix.valid, fix.lat_deg, reason) ||
      !parse_position_field(f[kLon], f[kEastWest], false, fix.valid, fix.lon_deg, reason) ||
      !parse_optional_decimal(f[kSpeed], "speed", 1e6, fix.speed_mps, reason) ||
      !parse_optional_decimal(f[kCourse], "course", 360.0, fix.course_deg, reason)) {
    return std::nullopt;
  }
  fix.speed_mps *= kMetresPerSecondPerKnot;  // NaN stays NaN
  return fix;
}

// Degrees as "ddmm.mmmmmmm" with the degree field `degree_digits` wide.
std::string format_angle(double angle_deg, int degree_digits, char positive, char negative) {
  constexpr long long kUnitsPerMinute = 10'000'000;
  const long long units = std::llround(std::fabs(angle_deg) * 60.0 * kUnitsPerMinute);
  const long long degrees = units / (60 * kUnitsPerMinute);
  const long long rest = units % (60 * kUnitsPerMinute);
  char buf[48];
  std::snprintf(buf, sizeof buf, "%0*lld%02lld.%07lld,%c", degree_digits, degrees, rest / kUnitsPerMinute,
                rest % kUnitsPerMinute, angle_deg < 0.0 ? negative : positive);
  return buf;
}

// An optional decimal with `decimals` digits after the point; empty when NaN.
std::string format_optional(double v, int decimals) {
  if (std::isnan(v)) return "";
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::optional<RmcFix> parse_sentence(std::string_view s, std::string& reason, bool& bad_checksum) {
  const auto body = checked_body(s, reason, bad_checksum);
  if (!body) return std::nullopt;
  const std::vector<std::string_view> fields = split_fields(*body);
  if (fields[kAddress] != "GPRMC" && fields[kAddress] != "GNRMC") {
    reason = "'" + std::string(fields[kAddress]) + "' is not a GPRMC sentence";
    return std::nullopt;
  }
  if (fields.size() < kMinFields || fields.size() > kMaxFields) {
    reason = "has " + std::to_string(fields.size() - 1) + " fields, RMC has 9 to 13";
    return std::nullopt;
  }
  return parse_fields(fields, reason);
}

}  // namespace

std::uint8_t nmea_checksum(std::string_view body) {
  unsigned sum = 0;
  for (const char c : body) sum ^= static_cast<unsigned char>(c);
  return static_cast<std::uint8_t>(sum);
}

std::optional<RmcFix> parse_gprmc(std::string_view sentence, Diagnostics& diag, std::string_view where) {
  std::string reason;
  bool bad_checksum = false;
  const auto fix = parse_sentence(strip_trailing(sentence), reason, bad_checksum);
  if (!fix) {
    diag.warn(bad_checksum ? WarningKind::kBadChecksum : WarningKind::kBadRecord,
              std::string(where) + ": NMEA sentence " + reason);
  }
  return fix;
}

std::string format_gprmc(const RmcFix& fix) {
  const std::int64_t centiseconds = fix.utc_ns >= 0 ? fix.utc_ns / 10'000'000 : (fix.utc_ns + 1) / 10'000'000 - 1;
  const std::int64_t cs_per_day = kSecondsPerDay * 100;
  const std::int64_t days = centiseconds >= 0 ? centiseconds / cs_per_day : (centiseconds + 1) / cs_per_day - 1;
  const std::int64_t cs_of_day = centiseconds - days * cs_per_day;
  const std::chrono::year_month_day ymd{std::chrono::sys_days{std::chrono::days{days}}};
  const int year = static_cast<int>(ymd.year());
  if (year < 1980 || year > 2079)
    throw ConfigError("format_gprmc: year " + std::to_string(year) + " is outside 1980-2079");

  char head[64];
  std::snprintf(head, sizeof head, "GPRMC,%02lld%02lld%02lld.%02lld,%c,", static_cast<long long>(cs_of_day / 360'000),
                static_cast<long long>(cs_of_day / 6000 % 60), static_cast<long long>(cs_of_day / 100 % 60),
                static_cast<long long>(cs_of_day % 100), fix.valid ? 'A' : 'V');
  std::string body = head;
  body += std::isnan(fix.lat_deg) ? std::string(",") : format_angle(fix.lat_deg, 2, 'N', 'S');
  body += ",";
  body += std::isnan(fix.lon_deg) ? std::string(",") : format_angle(fix.lon_deg, 3, 'E', 'W');
  body += "," + format_optional(fix.speed_mps / kMetresPerSecondPerKnot, 3);
  body += "," + format_optional(fix.course_deg, 1);
  char date[16];
  std::snprintf(date, sizeof date, ",%02u%02u%02d,,,%c", static_cast<unsigned>(ymd.day()),
                static_cast<unsigned>(ymd.month()), year % 100, fix.valid ? 'A' : 'N');
  body += date;
  char tail[8];
  std::snprintf(tail, sizeof tail, "*%02X\r\n", static_cast<unsigned>(nmea_checksum(body)));
  return "$" + body + tail;
}

}  // namespace terrascope
