// `brainshift bench engine`: speed and memory of the engine on procedural meshes.
#pragma once

#include "cli/command_line.h"

namespace brainshift::cli {

extern const char* const kBenchEngineHelp;
int run_bench_engine(const Arguments& args);

}  // namespace brainshift::cli
