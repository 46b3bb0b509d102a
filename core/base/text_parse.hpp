#pragma once
// Strict number parsing for the text formats we read (KITTI calib, OXTS, timestamps).

#include <optional>
#include <string_view>
#include <vector>

namespace terrascope {

// The whitespace-separated numbers of `text`, or nothing when any token is not a number.
std::optional<std::vector<double>> parse_doubles(std::string_view text);

std::string_view trim(std::string_view s);

// `v` as an int when it is a whole number an int holds (a field written "4" reads as 4.0);
// nothing for a fraction, a value out of int's range, NaN or infinity (where a plain
// static_cast would be undefined).
std::optional<int> whole_int(double v);

}  // namespace terrascope
