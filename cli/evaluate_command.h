// `brainshift evaluate`: scores forward displacement fields (ours, the rigid baseline's, or
// any other tool's) against ground truth by one path (intraop/ground_truth.h), in the
// paper's formats (Tables 1, 5, 6, % of shift corrected); `--phantom` runs the whole chain
// (phantom, model, both registrations, evaluation) in a temporary folder.
#pragma once

#include "cli/command_line.h"

namespace brainshift::cli {

extern const char* const kEvaluateHelp;
int run_evaluate(const Arguments& args);

}  // namespace brainshift::cli
