// Fuzz target: a KITTI calibration file, parsed and then queried the way the reader does.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/base/error.hpp"
#include "core/logs/kitti_calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto f = terrascope::KittiCalibFile::parse(std::string_view(reinterpret_cast<const char*>(data), size),
                                                     "fuzz.txt");
    (void)f.get("R", 9);
    (void)f.get("P_rect_02", 12);
  } catch (const terrascope::CalibrationError&) {
  }
  return 0;
}
