#pragma once
// Strict number parsing for the text formats we read (KITTI calib, OXTS, timestamps).

#include <optional>
#include <string_view>
#include <vector>

namespace terrascope {

// The whitespace-separated numbers of `text`, or nothing when any token is not a number.
std::optional<std::vector<double>> parse_doubles(std::string_view text);

std::string_view trim(std::string_view s);

}  // namespace terrascope
