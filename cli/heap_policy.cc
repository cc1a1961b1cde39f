#include "cli/heap_policy.h"

#include <malloc.h>

#include <algorithm>
#include <cstdlib>
#include <vector>

namespace brainshift::cli {
namespace {

constexpr std::size_t kMmapThresholdBytes = 32u << 20;  // glibc's largest allowed threshold
constexpr std::size_t kKeptFreeBytes = 1024u << 20;
constexpr std::size_t kPageBytes = 4096;

}  // namespace

// Large temporaries (the compliance's blocks of right-hand sides and CHOLMOD's solutions,
// 20-30 MB each, core/compliance.h; the probe nodes' compliance at each detection) are
// served from the heap and reused, not mapped afresh and faulted in page by page: glibc
// maps every block above its threshold anew, and on our VMs those page faults took 60%
// of the compliance precompute. The heap keeps up to kKeptFreeBytes of freed memory
// (glibc then trims all of it: at 512 MB a prepare's reserve_heap was given back at once),
// more than a colin27 build and registration use (daemon peak 0.79 GB): the heap stays at
// its high-water mark.
// One arena for all threads: the daemon builds and solves on its worker thread, and a
// thread's own arena (64 MB heaps, unmapped when empty) faulted the blocks in anew again
// (demo.sh: build job 27.6 s, prepare 2.4 s; 17.6 s and 0.65 s in the main arena).
void reuse_large_allocations() {
  mallopt(M_MMAP_THRESHOLD, static_cast<int>(kMmapThresholdBytes));
  mallopt(M_TRIM_THRESHOLD, static_cast<int>(kKeptFreeBytes));
  mallopt(M_ARENA_MAX, 1);
}

void reserve_heap(std::size_t bytes) {
  bytes = std::min(bytes, kKeptFreeBytes);
  // Free memory the heap holds is resident: glibc gives back only the top of the heap, and
  // only when more than kKeptFreeBytes is free there (after a build, nothing is to be done).
  if (mallinfo2().fordblks >= bytes) return;
  constexpr std::size_t kBlockBytes = kMmapThresholdBytes / 2;
  std::vector<void*> blocks;
  for (std::size_t held = 0; held < bytes; held += kBlockBytes) {
    void* block = std::malloc(kBlockBytes);
    if (block == nullptr) break;
    // One write a page faults it in (a memset to 0 may become calloc, which knows that
    // fresh memory is zero and writes nothing).
    volatile char* bytes_of_block = static_cast<volatile char*>(block);
    for (std::size_t b = 0; b < kBlockBytes; b += kPageBytes) bytes_of_block[b] = 1;
    blocks.push_back(block);
  }
  for (void* block : blocks) std::free(block);
}

}  // namespace brainshift::cli
