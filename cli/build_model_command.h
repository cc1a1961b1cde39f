// `brainshift build-model`: preop model building (§5.1) from a case folder or three
// volume files to a model bundle, with per-stage progress and optional export of every
// part as files 3D Slicer / ParaView open.
#pragma once

#include "cli/command_line.h"

namespace brainshift::cli {

extern const char* const kBuildModelHelp;
int run_build_model(const Arguments& args);

}  // namespace brainshift::cli
