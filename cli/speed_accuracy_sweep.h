// `brainshift sweep speed-accuracy`: the chart that chooses the default configuration.
// Mesh size, collision-surface spacing, decimation steps and solver iterations are varied
// one at a time around the default (plus coarse combinations); every configuration
// registers the same phantom cases through the product path (`brainshift register`), so
// its intraop time (volumes loaded to outputs written, from provenance.json) and its tumor
// and vessel landmark errors are what a user would get. The rigid baseline and elastix
// (rigid + B-spline mutual information, MRI to B-mode) are measured on the same cases as
// reference points. Writes a CSV per run and per configuration (means over the cases) and
// a scatter of intraop time against tumor error with the Pareto front and the default
// marked (scripts/plot_speed_accuracy.py, Debian's matplotlib).
#pragma once

#include "cli/command_line.h"

namespace brainshift::cli {

int run_speed_accuracy_sweep(const Arguments& args);

}  // namespace brainshift::cli
