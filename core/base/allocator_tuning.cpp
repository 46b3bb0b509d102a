#include "core/base/allocator_tuning.hpp"

#include <malloc.h>

namespace terrascope {

void configure_allocator_for_streaming() {
#if defined(__GLIBC__)
  // Blocks up to 256 MiB come from the heap (not per-allocation mmap), and the heap is only
  // trimmed when 512 MiB at its top are free: steady-state batches reuse the same pages.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  // One arena for all threads: the stages hand batches from thread to thread, and with an
  // arena per thread each one keeps its own free pages (five or six 64 MiB heaps, mostly
  // resident, on a textured drive with a map).
  mallopt(M_ARENA_MAX, 1);
#endif
}

void release_free_heap() {
#if defined(__GLIBC__)
  malloc_trim(0);
#endif
}

}  // namespace terrascope
