// Fuzz target: one OXTS text record.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/base/error.hpp"
#include "core/logs/kitti_oxts.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    terrascope::parse_oxts_line(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz:1");
  } catch (const terrascope::ParseError&) {
  }
  return 0;
}
