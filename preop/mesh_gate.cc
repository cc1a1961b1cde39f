#include "preop/mesh_gate.h"

#include "core/mesh_quality.h"
#include "preop/sliver_smoothing.h"
#include "preop/tet_flips.h"
#include "preop/tet_splits.h"

#include <algorithm>
#include <array>
#include <map>
#include <sstream>

namespace brainshift {
namespace {

struct BoundaryInfo {
  std::vector<int> node_tets;          // #N: tets per node
  std::vector<bool> boundary_node;     // #N
  std::vector<bool> tet_on_boundary;   // #T: has a face on the boundary
};

BoundaryInfo boundary_info(const TetMesh& mesh) {
  BoundaryInfo b;
  b.node_tets.assign(mesh.node_count(), 0);
  b.boundary_node.assign(mesh.node_count(), false);
  b.tet_on_boundary.assign(mesh.tet_count(), false);
  static constexpr std::array<std::array<int, 3>, 4> kFaces = {{{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}}};
  std::map<std::array<int, 3>, std::pair<int, int>> faces;  // sorted face -> (count, tet)
  for (int t = 0; t < mesh.tet_count(); ++t) {
    for (int c = 0; c < 4; ++c) ++b.node_tets[mesh.tets(t, c)];
    for (const auto& f : kFaces) {
      std::array<int, 3> key = {mesh.tets(t, f[0]), mesh.tets(t, f[1]), mesh.tets(t, f[2])};
      std::sort(key.begin(), key.end());
      auto& [count, tet] = faces[key];
      ++count;
      tet = t;
    }
  }
  for (const auto& [key, entry] : faces) {
    if (entry.first != 1) continue;
    b.tet_on_boundary[entry.second] = true;
    for (int n : key) b.boundary_node[n] = true;
  }
  return b;
}

// Keeps the tets flagged true (and their subdomain ids), dropping unused nodes.
void keep_tets(TetMesh& mesh, std::vector<std::uint8_t>& subdomains, const std::vector<bool>& keep) {
  TetMesh kept;
  kept.rest_positions_mm = mesh.rest_positions_mm;
  std::vector<std::uint8_t> kept_subdomains;
  std::vector<int> rows;
  for (int t = 0; t < mesh.tet_count(); ++t) {
    if (!keep[t]) continue;
    rows.push_back(t);
    if (!mesh.labels.empty()) kept.labels.push_back(mesh.labels[t]);
    if (!mesh.materials.empty()) kept.materials.push_back(mesh.materials[t]);
    kept_subdomains.push_back(subdomains[t]);
  }
  kept.tets.resize(static_cast<Eigen::Index>(rows.size()), 4);
  for (std::size_t i = 0; i < rows.size(); ++i) kept.tets.row(static_cast<Eigen::Index>(i)) = mesh.tets.row(rows[i]);
  // The largest component also drops the nodes no kept tet uses.
  const std::vector<int> largest = keep_largest_face_connected_component(kept);
  subdomains.clear();
  for (int t : largest) subdomains.push_back(kept_subdomains[t]);
  mesh = std::move(kept);
}

}  // namespace

MeshGateReport check_mesh_gate(const TetMesh& mesh, const MeshGateOptions& options) {
  MeshGateReport r;
  const BoundaryInfo b = boundary_info(mesh);
  for (int n = 0; n < mesh.node_count(); ++n) {
    r.thin_boundary_nodes += b.boundary_node[n] && b.node_tets[n] < options.min_boundary_node_tets;
    r.ear_nodes += b.boundary_node[n] && b.node_tets[n] < options.repair_below_tets;
  }
  r.min_dihedral_deg = mesh.tet_count() ? mesh_quality(mesh).min_dihedral_deg : 0;
  r.components = face_connected_component_count(mesh);
  std::ostringstream why;
  if (mesh.tet_count() == 0) why << "no tet left";
  else if (r.thin_boundary_nodes > 0)
    why << r.thin_boundary_nodes << " boundary nodes belong to fewer than " << options.min_boundary_node_tets << " tets";
  else if (r.min_dihedral_deg < options.min_dihedral_deg)
    why << "the smallest dihedral angle is " << r.min_dihedral_deg << " deg, below " << options.min_dihedral_deg << " deg";
  else if (r.components != 1)
    why << r.components << " face-connected components";
  r.reason = why.str();
  r.passed = r.reason.empty();
  return r;
}

MeshGateReport repair_mesh_for_gate(TetMesh& mesh, std::vector<std::uint8_t>& subdomains,
                                    const MeshGateOptions& options) {
  const FlipOptions flip_options{options.min_boundary_node_tets, options.min_dihedral_deg};
  const SplitOptions split_options{options.min_boundary_node_tets, options.repair_below_tets, options.min_dihedral_deg};
  FlipReport flips;
  SliverSmoothingOptions smoothing_options;
  smoothing_options.min_dihedral_deg = options.min_dihedral_deg;
  int splits = 0, moves = 0;
  // Flips, node moves for the slivers the flips left, then splits for the thin boundary
  // nodes: all keep the domain.
  const auto improve = [&] {
    const FlipReport f = improve_by_flips(mesh, subdomains, flip_options);
    flips.flips_23 += f.flips_23;
    flips.flips_32 += f.flips_32;
    moves += smooth_interior_slivers(mesh, subdomains, smoothing_options).moves;
    splits += split_for_thin_boundary_nodes(mesh, subdomains, split_options).splits;
  };
  improve();
  MeshGateReport r = check_mesh_gate(mesh, options);
  int rounds = 0, removed = 0;
  while (!r.passed && rounds < options.max_rounds && mesh.tet_count() > 0) {
    ++rounds;
    const BoundaryInfo b = boundary_info(mesh);
    std::vector<bool> keep(mesh.tet_count(), true);
    bool any = false;
    for (int t = 0; t < mesh.tet_count(); ++t) {
      bool ear = false;
      for (int c = 0; c < 4; ++c) {
        const int n = mesh.tets(t, c);
        ear = ear || (b.boundary_node[n] && b.node_tets[n] < options.repair_below_tets);
      }
      const bool boundary_sliver = b.tet_on_boundary[t] && min_dihedral_deg(mesh, t) < options.min_dihedral_deg;
      if (ear || boundary_sliver) {
        keep[t] = false;
        any = true;
      }
    }
    const int before = mesh.tet_count();
    keep_tets(mesh, subdomains, keep);
    removed += before - mesh.tet_count();
    improve();
    r = check_mesh_gate(mesh, options);
    if (!any && mesh.tet_count() == before) break;  // nothing this repair can remove
  }
  r.rounds = rounds;
  r.removed_tets = removed;
  r.flips_23 = flips.flips_23;
  r.flips_32 = flips.flips_32;
  r.splits = splits;
  r.node_moves = moves;
  return r;
}

std::string to_string(const MeshGateReport& r) {
  std::ostringstream s;
  s << (r.passed ? "gate passed" : "gate failed (" + r.reason + ")") << ": " << r.flips_23 << " 2-3 and " << r.flips_32
    << " 3-2 flips, " << r.node_moves << " node moves, " << r.splits << " 1-4 splits, " << r.removed_tets
    << " tets removed in " << r.rounds << " repair rounds; min dihedral "
    << r.min_dihedral_deg << " deg, " << r.thin_boundary_nodes
    << " boundary nodes in fewer than 4 tets (" << r.ear_nodes << " in 1-2), " << r.components << " component(s)";
  return s.str();
}

}  // namespace brainshift
