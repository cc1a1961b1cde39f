// Constraint rows of the KKT system (§4.3 eq. 11-13, §6.2).
//
// A row j acts on up to three collision vertices v with barycentric weights w and a
// unit normal n_j: its row of H is n_j^T spread as w_a n_j^T on each vertex's DOFs.
// Sign convention (DESIGN.md §5): the violation is
//     delta_j = n_j . (sum_a w_a x_a - p_j)
// with x the brain-side collision vertices and p_j the obstacle / target point, and
// the normal pointing from the obstacle into the free side. A force lambda_j applies
// h_j^T lambda_j to the brain. Laws:
//   bilateral   (Omega, dura folds):  delta_j = 0, lambda_j free;
//   unilateral  (Psi dura, beta probe, Signorini): delta_j >= 0, lambda_j >= 0,
//               lambda_j delta_j = 0 (the paper writes lambda < 0 for the same contact);
//               beta rows also have an upper force bound (delta_j < 0 allowed there);
//   bounded     (Phi vessels, eq. 25): delta_j = 0 unless |lambda_j| = f_max.
// Phi puts two rows per US point (two normals orthogonal to the MRA segment); the row
// across the sweep's edge of a vessel the edge cuts is unilateral with the upper bound
// f_max (core/constraint_detection.h).
#pragma once

#include <Eigen/Core>

#include <array>
#include <cmath>
#include <limits>
#include <string>

namespace brainshift {

enum class ConstraintKind { kDuraBilateral, kDuraUnilateral, kProbe, kVessel };  // Omega Psi beta Phi
constexpr int kConstraintKindCount = 4;
std::string to_string(ConstraintKind kind);

struct ConstraintRow {
  ConstraintKind kind = ConstraintKind::kDuraUnilateral;
  int vertex_count = 1;               // 1 (dura), 3 (probe), 2 (vessel)
  std::array<int, 3> vertices{};      // collision-vertex indices
  std::array<double, 3> weights{};    // barycentric weights
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // n_j, unit
  double violation_mm = 0;            // delta_j at the current positions
  double lower_force_n = -std::numeric_limits<double>::infinity();  // lambda_j >= lower
  double upper_force_n = std::numeric_limits<double>::infinity();   // lambda_j <= upper
  int source = -1;                    // the dura vertex, footprint point or US point it came from

  bool is_unilateral() const { return lower_force_n == 0; }  // Signorini, maybe with an upper force bound
  bool is_bounded() const { return std::isfinite(upper_force_n); }  // an upper force bound (Phi, beta)
  // lambda at the bound that limits it (|lambda| = f_max for Phi, lambda = f_beta for beta).
  bool at_force_bound(double lambda_n) const {
    return is_bounded() && std::abs(lambda_n) >= upper_force_n * (1 - 1e-9);
  }
  // h_j . u for collision displacements u (#3P, 3 * vertex + axis).
  double dot(const Eigen::VectorXd& collision_vector) const;
  // Adds h_j^T lambda to collision forces f (#3P).
  void add_force(double lambda_n, Eigen::VectorXd& collision_forces) const;
};

}  // namespace brainshift
