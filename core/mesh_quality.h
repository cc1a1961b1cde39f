// Element-quality statistics of a tet mesh, printed after meshing (issue: "quality
// statistics printed") and checked by the tests.
//
// Dihedral angles: the 6 interior angles between face pairs of each tet, in degrees
// (regular tet: 70.53). Radius ratio: 3 r_in / r_circ, in (0, 1], 1 for the regular tet,
// near 0 for slivers and needles. Edge lengths in mm.
#pragma once

#include "core/tet_mesh.h"

#include <Eigen/Core>

#include <array>
#include <string>

namespace brainshift {

struct MeshQuality {
  int nodes = 0;
  int tets = 0;
  double min_dihedral_deg = 0;
  double max_dihedral_deg = 0;
  double min_radius_ratio = 0;
  double mean_radius_ratio = 0;
  double mean_edge_mm = 0;
  double min_edge_mm = 0;
  double max_edge_mm = 0;
  int tets_below_5_deg = 0;  // tets with a dihedral angle under 5 degrees (slivers)
  double volume_mm3 = 0;     // total
};

MeshQuality mesh_quality(const TetMesh& mesh);

// The smallest of the 6 dihedral angles of tet t at rest, degrees.
double min_dihedral_deg(const TetMesh& mesh, int t);
// The same of the tet with corners p[0..3].
double min_dihedral_deg(const std::array<Eigen::Vector3d, 4>& p);
// 3 r_in / r_circ of the tet with corners p[0..3] (see above).
double radius_ratio(const std::array<Eigen::Vector3d, 4>& p);

// One line, e.g. "3612 nodes, 17044 tets, dihedral 9.8-160.1 deg, radius ratio min 0.21 mean 0.72, ...".
std::string to_string(const MeshQuality& quality);

}  // namespace brainshift
