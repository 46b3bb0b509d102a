#include "core/process_memory.hpp"

#include <unistd.h>

#include <fstream>

namespace terrascope {

std::optional<std::size_t> resident_set_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t size_pages = 0, resident_pages = 0;
  if (!(statm >> size_pages >> resident_pages)) return std::nullopt;
  return resident_pages * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
}

}  // namespace terrascope
