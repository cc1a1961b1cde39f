// `brainshift sweep localization`: what a localization error does (the paper's patient 3,
// §8.1.1). Each case's two US volumes are moved rigidly by an offset along the outward
// normal of its craniotomy (the case's craniotomy role: a phantom's), registered through the
// product path (`brainshift register`) three ways: ours with the defaults (pre-aligned when
// the footprint lies outside the brain surface, intraop/intraop_registration.h), ours never
// pre-aligned (intraop.rigid_prealign = 0) and rigid. Each field is scored two ways, because
// the data cannot say which error it is:
//  - against the case's truth: a probe calibration error, the US alone is wrong;
//  - against the truth moved by the same offset (the field minus the offset, scored): a
//    patient registration error, the tracked tools share it and following the US is right.
// Writes a CSV per run and the means per offset and method; offsets in mm, RAS.
#pragma once

#include "cli/command_line.h"

namespace brainshift::cli {

int run_localization_sweep(const Arguments& args);

}  // namespace brainshift::cli
