// Boundary conditions of the brain model, chosen automatically (§5.1.3):
//  - Omega: brain-surface vertices within omega_distance_mm of a falx or tentorium voxel
//    slide on those membranes (bilateral, §6.2.1);
//  - Psi:   every other surface vertex stays inside the dura (unilateral, §6.2.2);
//  - fixed: FE nodes of brainstem tets within fixed_base_height_mm above the brainstem's
//    lowest node (along RAS S), where the brainstem leaves the skull.
// Positions in patient RAS mm.
#pragma once

#include "core/collision_models.h"
#include "core/geometry.h"
#include "core/parameters.h"
#include "core/tet_mesh.h"

#include <cstdint>
#include <vector>

namespace brainshift {

struct BoundaryConditions {
  std::vector<int> omega_vertices;  // surface vertex indices, ascending
  std::vector<int> psi_vertices;    // surface vertex indices, ascending; disjoint from Omega
  std::vector<int> fixed_nodes;     // FE node indices, ascending
};

// tet_is_brainstem: #T flags. Throws std::invalid_argument when a set comes out empty
// (no surface near falx/tentorium, no brainstem tet), naming the set and the parameter.
BoundaryConditions choose_boundary_conditions(const TetMesh& mesh, const std::vector<bool>& tet_is_brainstem,
                                              const SurfaceMesh& surface, const Positions& falx_points_mm,
                                              const Positions& tentorium_points_mm, const ModelParameters& model);

}  // namespace brainshift
