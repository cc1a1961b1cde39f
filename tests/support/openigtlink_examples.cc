#include "tests/support/openigtlink_examples.h"

#include <cstdio>
#include <cstdlib>

namespace brainshift::testing {

int build_openigtlink_examples(const std::filesystem::path& examples, const std::filesystem::path& build,
                               const std::string& cmake, const std::vector<std::string>& targets) {
  if (!std::filesystem::exists(examples / "CMakeLists.txt")) {
    std::printf("openigtlink-examples not installed at %s: skipped\n", examples.c_str());
    return 77;
  }
  std::filesystem::create_directories(build);
  const std::string configure = "\"" + cmake + "\" -S \"" + examples.string() + "\" -B \"" + build.string() +
                                "\" -DCMAKE_BUILD_TYPE=Release -DEXECUTABLE_OUTPUT_PATH=\"" +
                                (build / "bin").string() + "\" > \"" + (build / "configure.log").string() + "\" 2>&1";
  std::string names;
  for (const std::string& t : targets) names += " " + t;
  const std::string compile = "\"" + cmake + "\" --build \"" + build.string() + "\" -j2 --target" + names + " > \"" +
                              (build / "build.log").string() + "\" 2>&1";
  if (std::system(configure.c_str()) != 0 || std::system(compile.c_str()) != 0) {
    std::printf("building the openigtlink examples failed: see %s\n", build.c_str());
    return 1;
  }
  return 0;
}

}  // namespace brainshift::testing
