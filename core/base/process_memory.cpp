#include "core/base/process_memory.hpp"

#include <malloc.h>
#include <unistd.h>

#include <atomic>
#include <fstream>

namespace terrascope {

std::optional<std::size_t> resident_set_bytes() {
  std::ifstream statm("/proc/self/statm");
  std::size_t size_pages = 0, resident_pages = 0;
  if (!(statm >> size_pages >> resident_pages)) return std::nullopt;
  return resident_pages * static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
}

std::size_t heap_in_use_bytes() {
  const struct mallinfo2 m = mallinfo2();
  return m.uordblks + m.hblkhd;
}

namespace {

std::atomic<std::int64_t> embree_bytes{0};

}  // namespace

bool count_embree_memory(void* /*user*/, ssize_t bytes, bool /*post*/) {
  embree_bytes.fetch_add(bytes, std::memory_order_relaxed);
  return true;  // never refuse an allocation
}

std::size_t embree_bytes_in_use() {
  const std::int64_t b = embree_bytes.load(std::memory_order_relaxed);
  return b > 0 ? static_cast<std::size_t>(b) : 0;
}

}  // namespace terrascope
