#include "core/base/text_parse.hpp"

#include <charconv>
#include <climits>
#include <cmath>

namespace terrascope {
namespace {
bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }
}  // namespace

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

std::optional<std::vector<double>> parse_doubles(std::string_view text) {
  std::vector<double> values;
  const char* p = text.data();
  const char* end = text.data() + text.size();
  while (true) {
    while (p < end && is_space(*p)) ++p;
    if (p == end) break;
    if (*p == '+') ++p;  // from_chars rejects a leading '+'
    double v = 0.0;
    const auto [next, ec] = std::from_chars(p, end, v);
    if (ec != std::errc{} || (next < end && !is_space(*next))) return std::nullopt;
    values.push_back(v);
    p = next;
  }
  return values;
}

std::optional<int> whole_int(double v) {
  // The comparisons are false for NaN; INT_MAX and INT_MIN are exact as doubles.
  if (!(v >= static_cast<double>(INT_MIN) && v <= static_cast<double>(INT_MAX)) || v != std::trunc(v)) {
    return std::nullopt;
  }
  return static_cast<int>(v);
}

}  // namespace terrascope
