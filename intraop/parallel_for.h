// A deterministic parallel loop on std::thread for the per-voxel passes of the image
// update (§6.3). The range [0, count) is cut into fixed blocks of block_size indices
// that worker threads take in turn; each index is processed exactly once by one
// thread, so a body that writes only the outputs of its own indices gives results
// that do not depend on the thread count or on scheduling.
#pragma once

#include <cstdint>
#include <functional>

namespace brainshift {

// Worker threads to use: thread_count when > 0, else std::thread::hardware_concurrency()
// (at least 1).
int resolve_thread_count(int thread_count);

// Calls body(begin, end) on consecutive blocks [begin, end) covering [0, count), from
// resolve_thread_count(thread_count) threads (the caller's thread is one of them).
// The first exception thrown by a body is rethrown after every thread has stopped.
void parallel_for(std::int64_t count, std::int64_t block_size, int thread_count,
                  const std::function<void(std::int64_t begin, std::int64_t end)>& body);

}  // namespace brainshift
