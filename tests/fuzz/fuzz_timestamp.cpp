// Fuzz target: a timestamps.txt line.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/base/timestamp.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)terrascope::parse_timestamp_ns(std::string_view(reinterpret_cast<const char*>(data), size));
  return 0;
}
