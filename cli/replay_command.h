// `brainshift replay`: plays a session recording against a daemon (--to HOST:PORT) or
// in-process without one (--offline, the same Service code on a LocalTransport), waits for
// each job's results before going on, and writes what comes back (server/replay.h,
// server/result_writer.h). The offline Pipeline comes from the caller's factory.
#pragma once

#include "cli/command_line.h"
#include "server/pipeline.h"

namespace brainshift::cli {

extern const char* const kReplayHelp;

// Returns 0 when every job of the session ended Done, 3 when one did not, 1 on an error.
int run_replay(const Arguments& args, const server::PipelineFactory& factory);

}  // namespace brainshift::cli
