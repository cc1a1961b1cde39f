// Craniotomy localization (Morin et al. 2017 §5.2.4). The probe footprint marks where the
// dura is open: a trimmed rigid ICP (core/rigid_icp.h) lays the footprint points on the
// preop brain surface, and every surface vertex within margin_mm of an aligned footprint
// point loses its dura contact (no Omega or Psi row), so the brain may move freely under
// the craniotomy while the probe contact (beta) holds it there.
// Positions in patient RAS mm, in the model's frame.
#pragma once

#include "core/collision_models.h"
#include "core/geometry.h"
#include "core/rigid_icp.h"

#include <vector>

namespace brainshift {

struct Craniotomy {
  std::vector<int> deactivated_dura_vertices;  // surface vertex indices, ascending
  IcpResult footprint_to_surface;              // footprint -> preop brain surface
  double footprint_distance_mm = 0;            // mean footprint-to-surface distance before ICP
};

// Throws std::invalid_argument on fewer than 3 footprint points or a negative margin.
Craniotomy locate_craniotomy(const Positions& footprint_mm, const SurfaceMesh& surface, double margin_mm);

}  // namespace brainshift
