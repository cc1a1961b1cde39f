// The process heap policy (cli/heap_policy.h): a reserve leaves that much free memory in
// the heap, resident, and a second reserve finds it there and grows nothing.
#include "cli/heap_policy.h"

#include <catch2/catch.hpp>

#include <malloc.h>

#include <fstream>
#include <string>

namespace {

long resident_kib() {
  std::ifstream in("/proc/self/status");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("VmRSS:", 0) == 0) return std::stol(line.substr(6));
  }
  return -1;
}

}  // namespace

TEST_CASE("reserve_heap leaves resident free memory in the heap, once", "[cli][heap]") {
  brainshift::cli::reuse_large_allocations();
  constexpr std::size_t kBytes = 96u << 20;
  const long before_kib = resident_kib();
  REQUIRE(before_kib > 0);
  brainshift::cli::reserve_heap(kBytes);
  const struct mallinfo2 after = mallinfo2();
  CHECK(after.fordblks >= kBytes);
  CHECK(resident_kib() - before_kib >= static_cast<long>(kBytes / 1024) * 9 / 10);
  brainshift::cli::reserve_heap(kBytes);
  CHECK(mallinfo2().arena == after.arena);  // the heap did not grow again
}
