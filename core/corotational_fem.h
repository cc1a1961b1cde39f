// Corotational linear tetrahedra (Morin et al. 2017 §4.1, eq. 1-3; Nesme 2005).
//
// Each element keeps its linear stiffness K_e = V B^T D B (12 x 12, N/mm) built once
// in the rest frame from E (N/mm^2) and nu. At positions x (mm) its rotation R_e is
// found by the QR method: an orthonormal frame from the first edge and the first
// face, R_e = F(x) F(x0)^T. Sign convention (DESIGN.md §5): the elastic force on the
// nodes is
//     f_el(x) = - sum_e R_e K_e (R_e^T x_e - x0_e)                       (eq. 1)
// which restores the rest shape, and the step stiffness is
//     K(x) = sum_e R_e K_e R_e^T                                          (eq. 3, 10)
// (the rotation's own derivative is left out, as in the paper: K is exact at stress-
// free states and off by a term proportional to the stress elsewhere).
// DOF ordering everywhere: 3 * node + axis (x, y, z).
//
// An element whose current frame is undefined (first edge or face collapsed) keeps
// the identity rotation and is counted as degenerate; an element whose signed volume
// turned <= 0 is counted as inverted. Both are reported, never turned into NaN.
//
// Compression barrier (issue 12). Corotated linear elasticity resists a volume loss
// only linearly and lets a tet pass through zero volume: point-like contact loads on
// small boundary tets crush them to ~1% of their volume in one linear step. With a
// barrier ratio J_min > 0, a tet whose volume ratio J = V(x) / V0 falls below J_min
// adds the energy
//     Psi_b = kappa V0 (J - J_min - J_min ln(J / J_min)),   kappa = E / (3 (1 - 2 nu))
// (kappa the bulk modulus), zero with zero slope at J_min, whose force on node a is
//     f_a = kappa (J_min - J) / J dV/dx_a:
// it pushes the tet back open, stiffening it in volume by about its own bulk modulus near
// J_min and without bound as J -> 0 (evaluated at max(J, 0.01), so that it stays finite
// at and past zero volume, states the solve rejects). It is zero above J_min (at small
// strains the model is the paper's). The quadratic barrier kappa V0 (J_min - J)^2 / 2
// it replaced has a finite force at J = 0 and let the probe rows crush tets to J = 0.000
// (3 of 12 suite cases stopped there; with this one 10 of 12 converged, the smallest J
// 0.28-0.61). It is a force only: the step stiffness K(x) and K0 leave it out.
#pragma once

#include "core/geometry.h"
#include "core/tet_mesh.h"

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <vector>

namespace brainshift {

using Matrix12d = Eigen::Matrix<double, 12, 12>;

struct ElementStateReport {
  int inverted_elements = 0;     // signed volume <= 0 at x
  int degenerate_rotations = 0;  // QR frame undefined at x: identity used
  int barrier_elements = 0;      // volume ratio J below the barrier's J_min at x
  double min_volume_ratio = 1;   // smallest J = V(x) / V0 over the elements
  bool finite = true;            // all forces finite
};

class CorotationalFem {
 public:
  // Validates the mesh (throws std::invalid_argument naming the problem).
  explicit CorotationalFem(const TetMesh& mesh);

  const TetMesh& mesh() const { return mesh_; }
  int dof_count() const { return 3 * mesh_.node_count(); }
  const Matrix12d& element_stiffness(int t) const { return element_stiffness_[t]; }

  // R_e at positions x (#N x 3, mm); *degenerate set when the frame is undefined.
  Eigen::Matrix3d element_rotation(int t, const Positions& x, bool* degenerate) const;

  // f_el(x) (eq. 1), #3N, N, plus the compression barrier's forces when
  // barrier_volume_ratio (J_min, in [0, 1)) is > 0. Fills the element rotations used.
  ElementStateReport elastic_forces(const Positions& x, Eigen::VectorXd& forces_n,
                                    std::vector<Eigen::Matrix3d>& rotations,
                                    double barrier_volume_ratio = 0) const;

  // K = sum_e R_e K_e R_e^T (eq. 10), 3N x 3N, N/mm.
  Eigen::SparseMatrix<double> stiffness(const std::vector<Eigen::Matrix3d>& rotations) const;
  // K0 = sum_e K_e (all rotations identity).
  Eigen::SparseMatrix<double> rest_stiffness() const;

  // Forces of plain linear elasticity, -K0 (x - x0); for comparisons only.
  Eigen::VectorXd linear_elastic_forces(const Positions& x) const;

 private:
  Eigen::Matrix3d rest_frame(int t) const;
  TetMesh mesh_;
  std::vector<Matrix12d> element_stiffness_;
  std::vector<Eigen::Matrix3d> rest_frames_;  // F(x0) per element
  std::vector<double> rest_volumes_;          // V0 per element (signed, > 0), mm^3
};

// Nodal loads of a body force density per tet (N/mm^3), lumped V_e b_e / 4 on each
// node: #3N, N.
Eigen::VectorXd lumped_body_forces(const TetMesh& mesh, const std::vector<Eigen::Vector3d>& density_n_per_mm3);

// Flattens #N x 3 positions to #3N (3 * node + axis) and back.
Eigen::VectorXd flatten(const Positions& x);
Positions unflatten(const Eigen::VectorXd& v);

}  // namespace brainshift
