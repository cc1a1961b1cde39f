// The parts of a model bundle as files 3D Slicer and ParaView open (positions RAS mm):
//   mesh.vtu      FE mesh; cell arrays "tumor" (0/1) and "youngs_modulus_n_per_mm2";
//                 point array "fixed" (0/1)
//   surface.vtp   collision / dura surface; point array "condition" (1 Omega, 2 Psi)
//   vessels.vtp   MRA skeleton as lines; point array "radius_mm" when known
#pragma once

#include "preop/model_bundle.h"

#include <string>

namespace brainshift {

// Creates `folder` if needed. Throws std::runtime_error naming a file it cannot write.
void export_model_files(const ModelBundle& bundle, const std::string& folder);

}  // namespace brainshift
