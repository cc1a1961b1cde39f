// Local reconnection of a tet mesh by 2-3 and 3-2 flips, for the FE mesh's quality gate
// (issue 12, mesh_gate.h):
//  - 2-3: the two tets sharing a face (x, y, z), with apexes v and q, become the three
//    tets around the edge (v, q). Valid when that edge crosses the face's interior: the
//    three new tets orient alike. No node loses a tet; v and q gain two.
//  - 3-2: the three tets around an interior edge (a, b) with ring (x, y, z) become
//    (x, y, z, a) and (x, y, z, b). Valid when the edge crosses the triangle (x, y, z).
//    a and b lose two tets, x, y and z one.
// A flip changes only the inside: the boundary faces, the node positions and the region
// covered stay, so the surfaces, the boundary conditions and the collision models built
// on them do not move. A flip joins only tets of one subdomain, label and material.
//
// improve_by_flips runs passes (a tet made or removed in a pass is not touched again in it)
// until one makes no flip, or max_passes:
//  1. a boundary node in fewer than min_boundary_node_tets tets (CGAL's "ears", which a
//     contact load spins): the 2-3 flip of the face opposite it in one of its tets, when
//     the new tets' smallest dihedral angle is at least min_dihedral_deg;
//  2. a tet with a dihedral angle below min_dihedral_deg: the 2-3 flip of one of its faces
//     or the 3-2 flip of one of its edges that raises the smallest dihedral angle of the
//     tets it replaces, and leaves no boundary node that had at least
//     min_boundary_node_tets tets below that.
#pragma once

#include "core/tet_mesh.h"

#include <cstdint>
#include <vector>

namespace brainshift {

struct FlipOptions {
  int min_boundary_node_tets = 4;
  double min_dihedral_deg = 10.0;
  int max_passes = 20;
};

struct FlipReport {
  int flips_23 = 0;
  int flips_32 = 0;
  int passes = 0;
};

// Flips `mesh` (its tets, labels, materials) and `subdomains` (#T) in place.
FlipReport improve_by_flips(TetMesh& mesh, std::vector<std::uint8_t>& subdomains, const FlipOptions& options);

}  // namespace brainshift
