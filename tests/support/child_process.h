// A child process for tests that drive real programs (the daemon binary, Debian's
// openigtlink-examples): argv[0] is a path, stdout and stderr go to `log`; killed with
// SIGKILL by its pid on destruction if still running. Plain POSIX, no project library
// (the protocol tests also build with clang).
#pragma once

#include <chrono>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace brainshift::testing {

class ChildProcess {
 public:
  // Throws std::runtime_error naming argv[0] when it cannot be started.
  ChildProcess(const std::vector<std::string>& argv, const std::filesystem::path& log);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;
  void signal(int sig);
  // The exit status (WEXITSTATUS, or 128 + signal) once it ended within `timeout`, else nullopt.
  std::optional<int> wait_exit(std::chrono::milliseconds timeout);
  std::string log_text() const;

 private:
  int pid_ = -1;
  std::filesystem::path log_;
};

}  // namespace brainshift::testing
