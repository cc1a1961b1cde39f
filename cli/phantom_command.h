// `brainshift phantom`: generates one phantom case folder with ground truth (issue 4;
// paper §7.2; DESIGN.md §6): preop/phantom/phantom_case.h does the work.
#pragma once

#include "cli/command_line.h"

namespace brainshift::cli {

extern const char* const kPhantomHelp;
int run_phantom(const Arguments& args);

}  // namespace brainshift::cli
