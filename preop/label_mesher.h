// Tetrahedral FE mesh from a subdomain volume with CGAL Mesh_3 (§5.1.2; DESIGN.md §8).
//
// The labeled-image domain of CGAL is seeded in every connected component of every
// subdomain (initialize_triangulation_from_labeled_image), refined to the size criteria,
// then perturbed until every dihedral angle is >= 10 deg (the mesh gate of mesh_gate.h;
// colin27 at 9 mm went from 2.9 to 10.0 deg in about 11 s) and exuded (without them CGAL
// leaves 0.1-0.7 degree slivers). Only the largest face-connected component of tets is kept: CGAL leaves small groups attached by
// an edge or a vertex, which make K0 singular. Tets come out positively oriented in RAS.
// Determinism: CGAL's random generators are seeded with `seed`, and perturbation and
// exudation run without a time limit, so the same volume and options give the same mesh.
// Sizes in mm; positions in patient RAS.
#pragma once

#include "core/tet_mesh.h"
#include "core/volume.h"

#include <cstdint>
#include <vector>

namespace brainshift {

struct LabelMeshingOptions {
  double cell_size_mm = 5.0;        // max circumradius of tets in subdomains other than below
  double fine_cell_size_mm = 3.0;   // max circumradius of tets in `fine_subdomain`
  int fine_subdomain = -1;          // subdomain code meshed with fine_cell_size_mm (-1: none)
  double facet_size_mm = 5.0;       // max circumradius of boundary facets
  double facet_distance_mm = 1.0;   // max distance facet circumcentre - label boundary
  double cell_radius_edge_ratio = 3.0;
  std::uint64_t seed = 1;
};

struct LabelMesh {
  TetMesh mesh;                          // labels and materials left empty
  std::vector<std::uint8_t> subdomains;  // #T, subdomain code of every tet
  int removed_tets = 0;                  // dropped: not in the largest face-connected component
};

// subdomains: 0 outside, other values are subdomain codes; the volume must have an empty
// border voxel layer. Throws std::invalid_argument when the volume is empty and
// std::runtime_error when CGAL produced no tet.
LabelMesh mesh_label_volume(const Volume<std::uint8_t>& subdomains, const LabelMeshingOptions& options);

}  // namespace brainshift
