// `brainshift reconstruct`: a PLUS sequence file of tracked 2D ultrasound frames to the
// US volumes that `register` reads (issue 16; reconstruction/volume_reconstruction.h,
// reconstruction/plus_sequence.h).
#pragma once

#include "cli/command_line.h"

namespace brainshift::cli {

extern const char* const kReconstructHelp;
int run_reconstruct(const Arguments& args);

}  // namespace brainshift::cli
