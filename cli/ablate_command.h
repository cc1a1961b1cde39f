// `brainshift ablate --case DIR`: what each signal contributes (issue 14 item 3). On one
// case it registers four times: footprint + dura only (constraints.vessel_rows=0),
// vessels + dura only (constraints.probe_rows=0), all constraints (the default) and the
// rigid vessel ICP, and prints each one's status, landmark residuals (vessel, tumor,
// structure), dense error against the true field when the case has one, and the count
// of rows of each kind, scored by evaluate's path (cli/case_scoring.h).
#pragma once

#include "cli/command_line.h"

namespace brainshift::cli {

extern const char* const kAblateHelp;
int run_ablate(const Arguments& args);

}  // namespace brainshift::cli
