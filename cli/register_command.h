// `brainshift register`: one intraoperative registration (§5.2, §6) from a model bundle and
// a tracked US acquisition (Doppler + B-mode) to the outputs of intraop/intraop_outputs.h,
// by the biomechanical method or the rigid baseline (--method rigid).
#pragma once

#include "cli/command_line.h"

namespace brainshift::cli {

extern const char* const kRegisterHelp;
// Exit code of a run whose solve did not converge and whose outputs were written on
// request (--accept-unconverged); without that flag such a run throws (exit code 1).
inline constexpr int kExitUnconverged = 3;
// Returns 0, or kExitUnconverged; throws on every failure.
int run_register(const Arguments& args);

}  // namespace brainshift::cli
