// Craniotomy localization (Morin et al. 2017 §5.2.4). The probe footprint marks where the
// dura is open: a trimmed rigid ICP (core/rigid_icp.h) lays the footprint points on the
// preop brain surface, and every surface vertex within margin_mm of a footprint point,
// aligned or as measured, loses its dura contact (no Omega or Psi row), so the brain may
// move freely under the craniotomy while the probe contact (beta) holds it there.
// The footprint's elevation over the preop surface tells where the probe sits: the brain
// sinks under the craniotomy (negative) and bulges out of it by little at most, so a
// footprint far outside the surface means mislocated US data (§8.1.1, patient 3).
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
  double footprint_elevation_mm = 0;           // median signed distance of the footprint points from the
                                               // preop surface before ICP: > 0 outside the brain, < 0 inside
};

// Throws std::invalid_argument on fewer than 3 footprint points, a negative margin or a
// surface without triangles (SurfaceMesh::validate for its indices).
Craniotomy locate_craniotomy(const Positions& footprint_mm, const SurfaceMesh& surface, double margin_mm);

}  // namespace brainshift
