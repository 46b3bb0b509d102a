#include "core/base/timestamp.hpp"

#include <charconv>
#include <chrono>
#include <cstdio>

#include "core/base/text_parse.hpp"

namespace terrascope {
namespace {

// Reads exactly `digits` decimal digits at s[pos].
std::optional<int> read_fixed(std::string_view s, std::size_t pos, std::size_t digits) {
  if (pos + digits > s.size()) return std::nullopt;
  int v = 0;
  for (std::size_t i = 0; i < digits; ++i) {
    const char c = s[pos + i];
    if (c < '0' || c > '9') return std::nullopt;
    v = v * 10 + (c - '0');
  }
  return v;
}

}  // namespace

std::optional<std::int64_t> parse_timestamp_ns(std::string_view text) {
  const std::string_view s = trim(text);
  // 0123456789012345678
  // YYYY-MM-DD HH:MM:SS
  if (s.size() < 19 || s[4] != '-' || s[7] != '-' || s[10] != ' ' || s[13] != ':' || s[16] != ':') {
    return std::nullopt;
  }
  const auto year = read_fixed(s, 0, 4);
  const auto month = read_fixed(s, 5, 2);
  const auto day = read_fixed(s, 8, 2);
  const auto hour = read_fixed(s, 11, 2);
  const auto minute = read_fixed(s, 14, 2);
  const auto second = read_fixed(s, 17, 2);
  if (!year || !month || !day || !hour || !minute || !second) return std::nullopt;
  // int64 nanoseconds reach from 1677 to 2262: keep well inside.
  if (*year < 1900 || *year > 2200) return std::nullopt;
  if (*hour > 23 || *minute > 59 || *second > 60) return std::nullopt;
  const std::chrono::year_month_day ymd{std::chrono::year{*year},
                                        std::chrono::month{static_cast<unsigned>(*month)},
                                        std::chrono::day{static_cast<unsigned>(*day)}};
  if (!ymd.ok()) return std::nullopt;

  std::int64_t fraction_ns = 0;
  if (s.size() > 19) {
    if (s[19] != '.' || s.size() == 20 || s.size() > 29) return std::nullopt;
    std::int64_t scale = 100'000'000;
    for (std::size_t i = 20; i < s.size(); ++i, scale /= 10) {
      if (s[i] < '0' || s[i] > '9') return std::nullopt;
      fraction_ns += (s[i] - '0') * scale;
    }
  }
  const auto days = std::chrono::sys_days{ymd}.time_since_epoch().count();
  const std::int64_t seconds =
      std::int64_t{days} * 86400 + std::int64_t{*hour} * 3600 + std::int64_t{*minute} * 60 + *second;
  return seconds * 1'000'000'000 + fraction_ns;
}

std::string format_timestamp(std::int64_t stamp_ns) {
  const std::int64_t ns = ((stamp_ns % 1'000'000'000) + 1'000'000'000) % 1'000'000'000;
  const std::int64_t seconds = (stamp_ns - ns) / 1'000'000'000;
  const std::int64_t day_seconds = ((seconds % 86400) + 86400) % 86400;
  const std::chrono::sys_days day{std::chrono::days{(seconds - day_seconds) / 86400}};
  const std::chrono::year_month_day ymd{day};
  char buf[48];
  std::snprintf(buf, sizeof buf, "%04d-%02u-%02u %02lld:%02lld:%02lld.%09lld", static_cast<int>(ymd.year()),
                static_cast<unsigned>(ymd.month()), static_cast<unsigned>(ymd.day()),
                static_cast<long long>(day_seconds / 3600), static_cast<long long>(day_seconds / 60 % 60),
                static_cast<long long>(day_seconds % 60), static_cast<long long>(ns));
  return buf;
}

std::string format_seconds(std::int64_t duration_ns) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f", static_cast<double>(duration_ns) * 1e-9);
  return buf;
}

std::int64_t wall_clock_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace terrascope
