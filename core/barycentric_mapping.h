// Barycentric mapping J from the FE mesh to collision-model vertices (§4.2, eq. 4-6).
//
// Each collision vertex is attached once, at rest, to the tet that contains it (or,
// outside the mesh, to the nearby tet that needs the least extrapolation, with its
// barycentric coordinates extrapolated so that linear fields stay exact). Then
//     u_col = J u_FE                                                      (eq. 5)
//     lambda_FE = J^T lambda_col                                          (eq. 6)
// J is #3P x #3N, sparse, 12 entries per collision vertex. Containing tets are found
// with a k-d tree over tet centroids (no all-points x all-tets loop).
#pragma once

#include "core/geometry.h"
#include "core/tet_mesh.h"

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <array>
#include <vector>

namespace brainshift {

struct BarycentricAttachment {
  int tet = -1;
  std::array<double, 4> weights{};  // sum to 1; all in [0, 1] when inside
  bool inside = true;               // false when attached to the nearest tet
};

class BarycentricMapping {
 public:
  BarycentricMapping() = default;
  // Attaches every row of points_mm (#P x 3, rest frame) to mesh.
  BarycentricMapping(const TetMesh& mesh, const Positions& points_mm);

  int point_count() const { return static_cast<int>(attachments_.size()); }
  int outside_count() const;
  const BarycentricAttachment& attachment(int i) const { return attachments_[i]; }
  const std::vector<BarycentricAttachment>& attachments() const { return attachments_; }

  // Positions of the collision vertices from FE node positions (#N x 3).
  Positions apply(const Positions& node_positions) const;
  // J (#3P x #3N).
  Eigen::SparseMatrix<double> jacobian(int node_count) const;
  // J^T f for collision forces f (#3P): FE nodal forces (#3N).
  Eigen::VectorXd apply_transpose(const Eigen::VectorXd& collision_forces, int node_count) const;

 private:
  std::vector<BarycentricAttachment> attachments_;
  std::vector<std::array<int, 4>> nodes_;  // the attached tet's nodes per point
};

}  // namespace brainshift
