#pragma once
// The process's resident memory, for the memory-over-time lines of `build` (Linux
// /proc/self/statm; nothing elsewhere).

#include <sys/types.h>

#include <cstddef>
#include <optional>

namespace terrascope {

std::optional<std::size_t> resident_set_bytes();
// The bytes malloc has handed out and not had back (glibc's mallinfo2: all arenas, mmapped
// blocks included). Resident memory above it is what the allocator keeps for reuse.
std::size_t heap_in_use_bytes();

// The bytes every Embree device of the process holds (BVHs, geometry buffers: Embree maps much
// of it itself, outside malloc). A device reports to it once count_embree_memory is its memory
// monitor: rtcSetDeviceMemoryMonitorFunction(device, &count_embree_memory, nullptr) (its
// signature is Embree's RTCMemoryMonitorFunction; base does not link Embree).
std::size_t embree_bytes_in_use();
bool count_embree_memory(void* user, ssize_t bytes, bool post);

}  // namespace terrascope
