// How the brainshift process uses glibc's heap: large temporaries reused rather than
// mapped and faulted in anew, and a heap grown ahead of a registration so that its first
// solve does not fault pages in either.
#pragma once

#include <cstddef>

namespace brainshift::cli {

// Sets glibc's malloc policy for the process (call first in main, before any thread).
void reuse_large_allocations();

// Makes the heap hold at least `bytes` of resident free memory: allocates them in blocks
// below the mmap threshold, touches every page and frees them (the trim threshold keeps
// them). Later allocations of the process are then served without page faults.
void reserve_heap(std::size_t bytes);

}  // namespace brainshift::cli
