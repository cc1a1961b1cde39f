// `brainshift register`: one intraoperative registration (§5.2, §6) from a model bundle and
// a tracked US acquisition (Doppler + B-mode) to the outputs of intraop/intraop_outputs.h,
// by the biomechanical method or the rigid baseline (--method rigid).
#pragma once

#include "cli/command_line.h"

namespace brainshift::cli {

extern const char* const kRegisterHelp;
int run_register(const Arguments& args);

}  // namespace brainshift::cli
