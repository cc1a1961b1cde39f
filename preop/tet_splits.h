// 1-4 splits for the FE mesh's quality gate (issue 12, mesh_gate.h), for the boundary
// nodes in fewer than min_boundary_node_tets tets that no flip raised (tet_flips.h), from
// min_node_tets up: ears (nodes in 1-2 tets, a tet hanging by one face) and the tets that
// hold them stay for the gate to remove, since splitting one does not attach it better.
//
// Splitting a tet (a, b, c, d) at an interior point p makes the four tets (p, b, c, d),
// (a, p, c, d), (a, b, p, d) and (a, b, c, p): each of a, b, c and d is then in two more
// tets, so a boundary node in 3 tets reaches 5. The new node p is interior, and the tet's
// faces stay faces of the new tets, so the boundary, the region covered and every other
// node stay; a new tet takes the split one's subdomain, label and material.
//
// p is chosen on a barycentric grid, p = sum_i k_i x_i / sum_i k_i with k_i in 1..7: the
// point whose four tets have the largest smallest dihedral angle. A split is made only
// when that angle is at least min_dihedral_deg and every new tet's radius ratio is at
// least min(min_radius_ratio, the split tet's), so that a split brings no sliver and no
// needle. Each thin boundary node takes the best split among its tets. A node whose tets
// admit none takes the best with radius ratios down to fallback_radius_ratio: on the
// suite's meshes, 1 node of each of 4 meshes needed it (its best split at >= 10 deg had a
// radius ratio of 0.065-0.075; the meshes' smallest is about 0.1). One that admits none
// even then stays thin (mesh_gate.h counts it against the gate).
#pragma once

#include "core/tet_mesh.h"

#include <cstdint>
#include <vector>

namespace brainshift {

struct SplitOptions {
  int min_boundary_node_tets = 4;
  int min_node_tets = 3;  // a boundary node in fewer tets is not split for
  double min_dihedral_deg = 10.0;
  double min_radius_ratio = 0.1;
  double fallback_radius_ratio = 0.06;
};

struct SplitReport {
  int splits = 0;  // tets split, one new node each
};

// Splits tets of `mesh` (its tets, labels, materials; new nodes appended to its rest
// positions) and `subdomains` (#T) in place.
SplitReport split_for_thin_boundary_nodes(TetMesh& mesh, std::vector<std::uint8_t>& subdomains,
                                          const SplitOptions& options);

}  // namespace brainshift
