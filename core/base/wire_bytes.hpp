#pragma once
// Little-endian fields of the robot link's datagrams and frames (docs/robot-link.md).

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace terrascope::wire {

static_assert(std::endian::native == std::endian::little, "the wire formats are little-endian");

template <typename T>
void put(std::byte* out, T v) {
  std::memcpy(out, &v, sizeof v);
}

template <typename T>
T get(const std::byte* in) {
  T v;
  std::memcpy(&v, in, sizeof v);
  return v;
}

// A stamp on the wire (nanoseconds since the Unix epoch or the robot's start) is taken only in
// [0, 2^62), up to the year 2116: within it the receiver's sums and differences of two stamps
// and their periods cannot overflow (a forged stamp near INT64_MIN or INT64_MAX would).
inline constexpr std::int64_t kMaxStampNs = std::int64_t{1} << 62;
inline bool stamp_in_range(std::int64_t ns) { return ns >= 0 && ns < kMaxStampNs; }

}  // namespace terrascope::wire
