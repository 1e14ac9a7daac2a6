// Terrell service: the process's allocator policy (glibc malloc), set once at start-up before
// any thread runs.
#pragma once

#include <cstddef>

namespace terrell::service {

// glibc only, and only for what the environment does not set (MALLOC_MMAP_THRESHOLD_,
// MALLOC_TRIM_THRESHOLD_): blocks up to kMmapThresholdBytes come from the heap instead of a
// fresh mapping each, and a heap's free top is returned to the system only past
// kTrimThresholdBytes. A frame's buffers and llvmpipe's 64 KiB scene blocks are then reused
// instead of faulted in anew each frame (page faults are dear on these VMs; docs/design/memory.md).
void tune_allocator();

// Gives the heaps' free pages back to the system (glibc malloc_trim: every arena, also free
// pages inside them), so that what one large frame needed does not stay in the RSS once the
// service is idle. A render worker calls it when it falls idle after work.
void return_free_memory();

// The process's resident set now (/proc/self/statm), bytes; 0 when it cannot be read.
std::size_t process_rss_bytes();

inline constexpr long kMmapThresholdBytes = 32L << 20;
inline constexpr long kTrimThresholdBytes = 16L << 20;

}  // namespace terrell::service
