#pragma once
// The process's resident memory, for the memory-over-time lines of `build` (Linux
// /proc/self/statm; nothing elsewhere).

#include <cstddef>
#include <optional>

namespace terrascope {

std::optional<std::size_t> resident_set_bytes();

}  // namespace terrascope
