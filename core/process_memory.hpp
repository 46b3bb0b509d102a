#pragma once
// The process's resident memory, for the memory-over-time lines of `build` (Linux
// /proc/self/statm; nothing elsewhere).

#include <cstddef>
#include <optional>

namespace terrascope {

std::optional<std::size_t> resident_set_bytes();
// The bytes malloc has handed out and not had back (glibc's mallinfo2: all arenas, mmapped
// blocks included). Resident memory above it is what the allocator keeps for reuse.
std::size_t heap_in_use_bytes();

// The bytes every Embree device of the process holds (BVHs, geometry buffers: Embree maps much
// of it itself, outside malloc). Devices report to it once watch_embree_device() is called on
// them.
std::size_t embree_bytes_in_use();
void watch_embree_device(void* device);  // an RTCDevice

}  // namespace terrascope
