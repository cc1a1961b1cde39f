// Quality gate of the FE brain mesh (issue 12), between meshing and everything that uses
// the mesh. A mesh passes when
//   - every boundary node belongs to at least min_boundary_node_tets tets (CGAL leaves
//     boundary nodes in 1-3 tets: "ears" that spin freely under a contact load);
//   - its smallest dihedral angle is at least min_dihedral_deg;
//   - its tets form one face-connected component.
// Repair, in this order, none of which changes the domain: 2-3 and 3-2 flips
// (tet_flips.h), which raise thin boundary nodes and open slivers; interior node moves
// (sliver_smoothing.h) for the slivers left; 1-4 splits (tet_splits.h), each adding an
// interior node, for the boundary nodes left in 3 tets. Then, in rounds until the gate
// holds or max_rounds, the same again after each: remove every tet that has a boundary
// node in fewer than repair_below_tets tets (ears: nodes in 1-2 tets spin freely) or a
// dihedral angle below the bound with a face on the boundary (a sliver inside cannot be
// removed without a hole), then keep the largest face-connected component. Node order and
// the per-tet subdomain ids follow the kept tets. Removing the tets of every node in 3
// tets as well erodes the surface (colin27, 9 mm: 2159 tets in 10 rounds, and new such
// nodes keep appearing), so those are split instead.
#pragma once

#include "core/tet_mesh.h"

#include <cstdint>
#include <string>
#include <vector>

namespace brainshift {

struct MeshGateOptions {
  int min_boundary_node_tets = 4;  // the gate
  int repair_below_tets = 3;       // the repair removes ears below this
  double min_dihedral_deg = 10.0;
  int max_rounds = 30;
};

struct MeshGateReport {
  bool passed = false;
  int rounds = 0;                 // repair rounds run
  int flips_23 = 0;               // by the repair (tet_flips.h)
  int flips_32 = 0;
  int node_moves = 0;             // interior node moves by the repair (sliver_smoothing.h)
  int splits = 0;                 // 1-4 splits by the repair (tet_splits.h), one node added each
  int removed_tets = 0;           // by the repair (ears, boundary slivers, detached groups)
  int thin_boundary_nodes = 0;    // left after repair: boundary nodes below the degree bound
  int ear_nodes = 0;              // left after repair: boundary nodes below repair_below_tets
  double min_dihedral_deg = 0;    // after repair
  int components = 0;             // after repair
  std::string reason;             // why it failed, naming the check and the value
};

// The checks alone.
MeshGateReport check_mesh_gate(const TetMesh& mesh, const MeshGateOptions& options);

// Repairs `mesh` (and `subdomains`, #T, one id per tet) in place, then checks it.
MeshGateReport repair_mesh_for_gate(TetMesh& mesh, std::vector<std::uint8_t>& subdomains,
                                    const MeshGateOptions& options);

// "gate passed: 34 2-3 and 0 3-2 flips, 2 node moves, 20 1-4 splits, 0 tets removed in 0
// repair rounds; min dihedral 10.1 deg, ..." for the build report.
std::string to_string(const MeshGateReport& report);

}  // namespace brainshift
