// Debian's openigtlink-examples (DESIGN.md §9) built for the interop tests: the package ships
// sources only; they configure and build against the system library with CMake. The
// protocol and server interop tests share one build folder (ctest RESOURCE_LOCK keeps them
// from building it at the same time; the second build is a no-op).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace brainshift::testing {

// Builds `targets` of the examples at `examples` into `build`/bin with `cmake`. Returns 0
// when built, 77 (ctest's skip code) when the package is not installed, 1 when the build
// failed (the message names the log folder).
int build_openigtlink_examples(const std::filesystem::path& examples, const std::filesystem::path& build,
                               const std::string& cmake, const std::vector<std::string>& targets);

}  // namespace brainshift::testing
