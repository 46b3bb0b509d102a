#pragma once
// Little-endian fields of the robot link's datagrams and frames (docs/robot-link.md).

#include <bit>
#include <cstddef>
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

}  // namespace terrascope::wire
