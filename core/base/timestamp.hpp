#pragma once
// Wall-clock timestamps as nanoseconds since the Unix epoch.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace terrascope {

// Parses "YYYY-MM-DD HH:MM:SS[.fffffffff]" (KITTI's timestamps.txt lines), taken as UTC.
std::optional<std::int64_t> parse_timestamp_ns(std::string_view text);

// The inverse of parse_timestamp_ns: "YYYY-MM-DD HH:MM:SS.fffffffff" (UTC).
std::string format_timestamp(std::int64_t stamp_ns);

// The system's wall clock now, as nanoseconds since the Unix epoch: what the link's stamps and
// epochs are measured against (steady time is for durations; this is for times shared with
// another machine).
std::int64_t wall_clock_ns();

// Seconds with 3 decimals, for log lines.
std::string format_seconds(std::int64_t duration_ns);

}  // namespace terrascope
