#include "intraop/parallel_for.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace brainshift {

int resolve_thread_count(int thread_count) {
  if (thread_count > 0) return thread_count;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

void parallel_for(std::int64_t count, std::int64_t block_size, int thread_count,
                  const std::function<void(std::int64_t, std::int64_t)>& body) {
  if (block_size <= 0) throw std::invalid_argument("parallel_for: block size " + std::to_string(block_size) + " <= 0");
  if (count <= 0) return;
  const std::int64_t blocks = (count + block_size - 1) / block_size;
  const int threads = static_cast<int>(std::min<std::int64_t>(resolve_thread_count(thread_count), blocks));
  std::atomic<std::int64_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    for (;;) {
      const std::int64_t b = next.fetch_add(1);
      if (b >= blocks) return;
      try {
        body(b * block_size, std::min(count, (b + 1) * block_size));
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next.store(blocks);  // stop handing out blocks
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(threads - 1);
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  work();
  for (std::thread& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace brainshift
