#pragma once
// Process-wide allocator settings for the pipeline's per-batch buffers.

namespace terrascope {

// Keeps freed memory in the heap for reuse instead of returning it to the kernel. Every batch
// allocates and frees megabytes of points and voxels; with glibc's defaults those come from
// fresh mmap'd pages each time, and a fresh page fault costs ~14 µs on our VMs (docs/toolchain.md):
// registration of a KITTI sweep went from ~6 ms to ~1.2 ms median with this. All threads
// share one arena: on a 5-minute textured drive with a map (terrascope-cli build --sim 300
// --map … --texture cpu --rss-every 10) the resident set was 30–40 MB lower all the way
// (peak 435 MB, was 473) at the same speed; jemalloc (LD_PRELOAD, muzzy decay off) did no
// better (peak 460 MB). Call once, at the start of main(), before any thread starts.
void configure_allocator_for_streaming();

// Returns the heap's free pages to the kernel (glibc's malloc_trim): with the settings above
// freed memory stays resident, and over a long drive the heap's free space grows as it
// fragments. Measured on a 4-minute simulator drive with a map (terrascope-cli build --sim 240
// --map …, trimming every 20 s): 533 → 375 MB resident at the end, same wall time (451 s), as
// only the pages freed since the last call are faulted in again. The pipeline calls it at a
// low rate (PipelineConfig::release_period_ns).
void release_free_heap();

}  // namespace terrascope
