// Shared fixture of the CLI tests: the brainshift binary run as a child process, and one
// ellipsoid phantom case with its model bundle made by the binary on first use, in a
// temporary folder of the test process (removed at exit).
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace brainshift::cli_testing {

struct Outcome {
  int status = -1;   // exit status
  std::string log;   // stdout and stderr
};

// The test process's temporary folder.
const std::filesystem::path& work_folder();
// Runs `brainshift args...`, logging to work_folder()/log_name.log; at most 5 minutes.
Outcome run_brainshift(std::vector<std::string> args, const std::string& log_name);
// The ellipsoid phantom case (seed 1) with model.bsm.
const std::filesystem::path& phantom_case();
// A CSV a command wrote (no quoted commas), as one map column -> value per row.
std::vector<std::map<std::string, std::string>> read_csv(const std::filesystem::path& path);

}  // namespace brainshift::cli_testing
