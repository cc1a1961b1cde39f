// `brainshift status --to HOST:PORT`: asks a running daemon for its GET_STATUS answer
// (server/README.md, "Message types accepted") and prints the status JSON on stdout. For an
// operator, and the container's HEALTHCHECK (docker/Dockerfile).
#pragma once

#include "cli/command_line.h"

namespace brainshift::cli {

extern const char* const kStatusHelp;

// Returns 0 when the daemon answered with STATUS code 1 (OK). Throws std::runtime_error naming
// HOST:PORT when the connection is refused, nothing answers within --timeout-ms, or the
// daemon answers with an error STATUS.
int run_status(const Arguments& args);

}  // namespace brainshift::cli
