// brainshift_fake: `brainshift serve` and `brainshift replay` with the FakePipeline, for the
// tests that need a daemon in its own process (signals, SIGKILL, restart) and for the
// benchmark. Extra flags, removed before the command sees the rest:
//   --fake-hold-builds          every model build waits forever inside "compliance", after
//                               writing half its bundle (until cancelled or killed)
//   --fake-hold-registrations   every registration waits inside "solve"
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "cli/replay_command.h"
#include "cli/serve_command.h"
#include "tests/server/fake_pipeline.h"

int main(int argc, char** argv) {
  spdlog::set_default_logger(spdlog::stderr_color_mt("brainshift_fake"));
  std::vector<std::string> args(argv + 1, argv + argc);
  auto take = [&](const std::string& flag) {
    const auto it = std::find(args.begin(), args.end(), flag);
    if (it == args.end()) return false;
    args.erase(it);
    return true;
  };
  const bool hold_builds = take("--fake-hold-builds");
  const bool hold_registrations = take("--fake-hold-registrations");
  const brainshift::server::PipelineFactory factory = [&](const brainshift::Parameters&) {
    auto p = std::make_unique<brainshift::server::testing::FakePipeline>();
    if (hold_builds) p->build_gate.close();
    if (hold_registrations) p->register_gate.close();
    return std::unique_ptr<brainshift::server::Pipeline>(std::move(p));
  };
  try {
    if (args.empty()) throw std::invalid_argument("usage: brainshift_fake serve|replay ...");
    const brainshift::cli::Arguments rest(std::vector<std::string>(args.begin() + 1, args.end()));
    if (args[0] == "serve") return brainshift::cli::run_serve(rest, factory);
    if (args[0] == "replay") return brainshift::cli::run_replay(rest, factory);
    throw std::invalid_argument("unknown command '" + args[0] + "'");
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
