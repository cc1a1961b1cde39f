// Tetrahedral finite-element mesh of the brain, in patient RAS millimetres.
//
// Nodes are rest positions x0 (N x 3, mm); tets are 4 node indices each; every tet
// carries a tissue label and its material (E in N/mm^2, nu). validate() refuses an
// empty mesh, out-of-range indices, repeated nodes in a tet, degenerate tets and
// inverted tets (negative signed volume), naming the first offending tet, so that
// nothing downstream divides by a zero volume.
//
// Orientation convention: a tet (a, b, c, d) is positive when
// (b - a) . ((c - a) x (d - a)) > 0.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

namespace brainshift {

enum class TissueLabel : std::uint8_t { kBrain = 0, kTumor = 1 };

struct Material {
  double youngs_modulus_n_per_mm2 = 1.5e-3;  // E > 0
  double poisson_ratio = 0.45;                // nu in (-1, 0.5)
};

struct TetMesh {
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> rest_positions_mm;  // #N x 3
  Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor> tets;                  // #T x 4
  std::vector<TissueLabel> labels;                                              // #T
  std::vector<Material> materials;                                              // #T

  int node_count() const { return static_cast<int>(rest_positions_mm.rows()); }
  int tet_count() const { return static_cast<int>(tets.rows()); }

  // Signed volume (mm^3) of tet t at the given positions (#N x 3).
  template <class Positions>
  double signed_volume(int t, const Positions& x) const {
    const Eigen::Vector3d a = x.row(tets(t, 0)).transpose();
    const Eigen::Vector3d b = x.row(tets(t, 1)).transpose();
    const Eigen::Vector3d c = x.row(tets(t, 2)).transpose();
    const Eigen::Vector3d d = x.row(tets(t, 3)).transpose();
    return (b - a).dot((c - a).cross(d - a)) / 6.0;
  }

  // Sets every tet's material from its label.
  void assign_materials(const Material& brain, const Material& tumor);

  // Throws std::invalid_argument naming the problem (see header comment).
  // A tet is degenerate when its volume is below relative_volume_tolerance times
  // the cube of its longest edge (a regular tet has 0.118).
  void validate(double relative_volume_tolerance = 1e-6) const;
};

// Checks a material: throws std::invalid_argument naming E or nu when out of range.
void validate_material(const Material& material);

// Boundary triangles (faces belonging to exactly one tet), oriented outward
// (counter-clockwise seen from outside), as node indices (#F x 3).
Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> boundary_faces(const TetMesh& mesh);

// Number of face-connected components of the tets (two tets are connected when
// they share a face). A valid FE model has exactly one (DESIGN.md section 8).
int face_connected_component_count(const TetMesh& mesh);

// Component id (0, 1, ...) of every tet, numbered in order of first appearance (#T).
std::vector<int> face_connected_components(const TetMesh& mesh);

// Keeps only the largest face-connected component (CGAL Mesh_3 leaves small groups
// attached by an edge or a vertex, which make K0 singular: DESIGN.md section 8) and
// drops the nodes no kept tet uses; node and tet order are preserved. Returns the old
// indices of the kept tets.
std::vector<int> keep_largest_face_connected_component(TetMesh& mesh);

}  // namespace brainshift
