// `brainshift session`: a recording of what a navigation console would send for one case
// folder (upload of MRI, labels and MRA, BuildModel, one US acquisition), for `brainshift
// replay` against a daemon (server/session_builder.h).
#pragma once

#include "cli/command_line.h"

namespace brainshift::cli {

extern const char* const kSessionHelp;
int run_session(const Arguments& args);

}  // namespace brainshift::cli
