// `brainshift sweep robustness`: the Fig. 12 grid of the paper (§7.2.2, §8.2) on a phantom:
// vessels removed x points added by the skeleton noise model, several noise draws per cell
// on one deformation, the median of the draws' mean landmark errors per cell, for our
// method and the rigid baseline side by side; a CSV and, through Debian's matplotlib,
// heatmaps (PNG).
#pragma once

#include "cli/command_line.h"

namespace brainshift::cli {

extern const char* const kSweepHelp;
int run_sweep(const Arguments& args);

}  // namespace brainshift::cli
