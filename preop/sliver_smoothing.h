// Interior node moves that open slivers, for the FE mesh's quality gate (issue 12,
// mesh_gate.h): the tets below min_dihedral_deg that no flip opened (tet_flips.h). The gate
// can remove a sliver with a face on the boundary, but not one inside without a hole.
//
// For each such tet, each of its nodes that is free to move (not on the boundary, and all
// of its tets in one subdomain, so that no surface and no tissue interface moves) tries
// these positions:
//   - towards the centroid of its neighbours, x + s (c - x), s = 1/4, 1/2, 3/4, 1;
//   - off the face opposite it in the sliver, x +- s L n, s = 0.05, 0.1, 0.2, 0.3, with n
//     that face's unit normal and L the node's mean edge length;
// and moves to the one giving its tets the largest smallest dihedral angle, when that is
// larger than now, every tet stays oriented, and every tet's radius ratio stays at least
// min(min_radius_ratio, the smallest of its tets now). Passes repeat until one moves no
// node, or max_passes. Topology, boundary nodes and the region covered do not change.
#pragma once

#include "core/tet_mesh.h"

#include <cstdint>
#include <vector>

namespace brainshift {

struct SliverSmoothingOptions {
  double min_dihedral_deg = 10.0;
  double min_radius_ratio = 0.1;
  int max_passes = 10;
};

struct SliverSmoothingReport {
  int moves = 0;   // node moves made
  int passes = 0;
};

// Moves nodes of `mesh` in place; `subdomains` (#T) tells which tets share a subdomain.
SliverSmoothingReport smooth_interior_slivers(TetMesh& mesh, const std::vector<std::uint8_t>& subdomains,
                                              const SliverSmoothingOptions& options);

}  // namespace brainshift
