#include "tests/cli/cli_fixture.h"

#include "tests/support/child_process.h"

#include <catch2/catch.hpp>

#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>

namespace brainshift::cli_testing {

namespace fs = std::filesystem;

const fs::path& work_folder() {
  static const fs::path dir = fs::temp_directory_path() / ("brainshift-cli-test-" + std::to_string(::getpid()));
  static const struct RemovedAtExit {  // destroyed before dir
    ~RemovedAtExit() {
      std::error_code ignored;
      fs::remove_all(dir, ignored);
    }
  } removed_at_exit;
  return dir;
}

Outcome run_brainshift(std::vector<std::string> args, const std::string& log_name) {
  args.insert(args.begin(), BRAINSHIFT_BINARY);
  fs::create_directories(work_folder());  // the log goes there, whichever test runs first
  const fs::path log = work_folder() / (log_name + ".log");
  brainshift::testing::ChildProcess child(args, log);
  const auto status = child.wait_exit(std::chrono::minutes(5));
  REQUIRE(status.has_value());
  return {*status, child.log_text()};
}

// The ellipsoid case folder with model.bsm, made on first use.
const fs::path& phantom_case() {
  static const fs::path dir = [] {
    const fs::path d = work_folder() / "case";
    fs::create_directories(work_folder());
    REQUIRE(run_brainshift({"phantom", "ellipsoid", "--seed", "1", "--out", d.string()}, "phantom").status == 0);
    REQUIRE(run_brainshift({"build-model", "--case", d.string()}, "build").status == 0);
    return d;
  }();
  return dir;
}

std::vector<std::map<std::string, std::string>> read_csv(const fs::path& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  const auto split = [](const std::string& text) {
    std::vector<std::string> fields;
    std::stringstream s(text);
    std::string field;
    while (std::getline(s, field, ',')) fields.push_back(field);
    return fields;
  };
  if (std::getline(in, line)) header = split(line);
  while (std::getline(in, line)) {
    const std::vector<std::string> fields = split(line);
    REQUIRE(fields.size() == header.size());
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size(); ++i) row[header[i]] = fields[i];
    rows.push_back(row);
  }
  return rows;
}

}  // namespace brainshift::cli_testing
