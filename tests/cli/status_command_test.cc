// `brainshift status` against `brainshift serve`, both as a user runs them (child
// processes): a running daemon answers with its status JSON and exit 0; once the daemon has
// stopped, the same address gives exit 1 and an error that names it.
#include "tests/cli/cli_fixture.h"
#include "tests/support/child_process.h"

#include <catch2/catch.hpp>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

namespace fs = std::filesystem;
using namespace brainshift::cli_testing;

namespace {

// The port `serve --port-file` wrote, waiting at most 60 s for the daemon to start.
int wait_port(const fs::path& port_file) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (std::chrono::steady_clock::now() < deadline) {
    int port = 0;
    if (std::ifstream(port_file) >> port) return port;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  FAIL("serve wrote no port to " << port_file);
  return 0;
}

}  // namespace

TEST_CASE("status: exit 0 with the status JSON from a running daemon and exit 1 naming HOST:PORT once it has stopped",
          "[cli][status]") {
  const fs::path dir = work_folder() / "status";
  fs::create_directories(dir);
  const fs::path port_file = dir / "serve.port";
  brainshift::testing::ChildProcess daemon({BRAINSHIFT_BINARY, "serve", "--port", "0", "--store",
                                            (dir / "store").string(), "--port-file", port_file.string()},
                                           dir / "serve.log");
  const std::string address = "127.0.0.1:" + std::to_string(wait_port(port_file));

  const Outcome up = run_brainshift({"status", "--to", address, "--timeout-ms", "5000"}, "status-up");
  INFO(up.log);
  CHECK(up.status == 0);
  for (const char* field : {"\"pipeline\"", "\"uptime_s\"", "\"sessions\"", "\"cases\"", "\"jobs\"", "\"rss_kib\""}) {
    CHECK_THAT(up.log, Catch::Contains(field));
  }

  daemon.signal(SIGTERM);
  REQUIRE(daemon.wait_exit(std::chrono::seconds(30)) == 0);
  const Outcome down = run_brainshift({"status", "--to", address, "--timeout-ms", "2000"}, "status-down");
  INFO(down.log);
  CHECK(down.status == 1);
  CHECK_THAT(down.log, Catch::Contains("no status from the daemon at " + address));
  CHECK_THAT(down.log, Catch::Contains("Connection refused"));
}
