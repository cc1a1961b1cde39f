// `brainshift serve`: runs the daemon (server/daemon.h) until SIGTERM or SIGINT.
//
// The Pipeline comes from the caller's factory (cli/main.cc plugs in the real one; the tests
// a FakePipeline), so this file knows nothing of meshing or solving. The wire interface is
// documented in server/README.md.
#pragma once

#include "cli/command_line.h"
#include "server/daemon.h"
#include "server/pipeline.h"

namespace brainshift::cli {

extern const char* const kServeHelp;

// The daemon options given by the flags of `brainshift serve` (see kServeHelp). Throws
// std::invalid_argument naming a bad flag value.
server::DaemonOptions serve_options(const Arguments& args);

// Serves until SIGTERM or SIGINT; returns the process exit code (0 after a clean shutdown).
int run_serve(const Arguments& args, const server::PipelineFactory& factory);

}  // namespace brainshift::cli
