// Compliance of the collision vertices, C = J K0^-1 J^T (§4.4.3 with DESIGN.md §5).
//
// The paper precomputes a dense K0^-1 (3N x 3N). The constraints only ever see the
// collision vertices (brain surface + MRA skeleton, interior vessel points included),
// so we precompute just their block: C = J K0^-1 J^T, #3P x #3P, by solving
// K0 Y = J^T with CHOLMOD on blocks of right-hand sides (BLAS-3 supernodal solves)
// and multiplying C = J Y block by block. Memory is (3P)^2 floats, never (3N)^2.
// Storage is float (half the memory of double; entries are accumulated in double
// and rounded once). Measured effect (compliance_test): 3e-7 relative change of the
// forces of an all-bilateral solve.
//
// A step's Delassus operator W = H C H^T (eq. 18) is then formed lazily, column by
// column, for the rows the Gauss-Seidel actually moves (DelassusOperator).
//
// The probe rows act on FE boundary nodes chosen intraop, where the probe face lies
// (core/constraint_detection.h), not on stored collision vertices. ExtendedCompliance
// appends those k nodes as collision vertices P..P+k-1: with E selecting their DOFs,
//     C_ext = [J; E] K0^-1 [J; E]^T = [[C, J Y], [(J Y)^T, E Y]],  Y = K0^-1 E^T (#3N x 3k)
// by one block solve at each detection, of 3 right-hand sides per node that the previous
// detection did not hold.
#pragma once

#include "core/constraints.h"
#include "core/sparse_cholesky.h"

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <memory>
#include <vector>

namespace brainshift {

class Compliance {
 public:
  Compliance() = default;
  // j: the mapping's Jacobian (#3P x #3N); block_columns: RHS per CHOLMOD solve.
  Compliance(const SparseCholesky& k0, const Eigen::SparseMatrix<double>& j, int block_columns = 384);
  explicit Compliance(Eigen::MatrixXf matrix) : c_(std::move(matrix)) {}

  int vertex_count() const { return static_cast<int>(c_.rows() / 3); }
  const Eigen::MatrixXf& matrix() const { return c_; }  // mm/N

 private:
  Eigen::MatrixXf c_;
};

// The stored compliance of the P collision vertices extended by k FE nodes.
class ExtendedCompliance {
 public:
  // No extra node.
  explicit ExtendedCompliance(const Compliance& base);
  // nodes: FE node indices, appended as collision vertices P, P+1, ...; j: the mapping's
  // Jacobian (#3P x #3N). With `previous` (the same base), the blocks of nodes it already
  // holds are copied from it and only the new nodes' columns are solved for.
  ExtendedCompliance(const Compliance& base, const SparseCholesky& k0, const Eigen::SparseMatrix<double>& j,
                     std::vector<int> nodes, const ExtendedCompliance* previous = nullptr);
  int solved_nodes() const { return solved_nodes_; }  // nodes whose columns this one solved for

  int vertex_count() const { return base_vertices_ + static_cast<int>(nodes_.size()); }
  const std::vector<int>& nodes() const { return nodes_; }  // FE node of vertex P + s
  // The 3 x 3 block (a, b) of C_ext, mm/N.
  Eigen::Matrix3d block(int a, int b) const;
  // Adds C_ext times the load v on vertex a (column block a of C_ext times v) to out
  // (#3(P + k)).
  void add_times(int a, const Eigen::Vector3d& v, Eigen::VectorXd& out) const;

 private:
  const Compliance* base_;
  int base_vertices_ = 0;
  std::vector<int> nodes_;
  int solved_nodes_ = 0;
  Eigen::MatrixXd cross_;  // J Y, #3P x 3k
  Eigen::MatrixXd nodal_;  // E Y, #3k x 3k
};

// W = H C H^T for a set of rows, with columns built on demand and cached.
class DelassusOperator {
 public:
  // The compliance must outlive the operator.
  DelassusOperator(const ExtendedCompliance& compliance, const std::vector<ConstraintRow>& rows);
  // Rows on the stored collision vertices only.
  DelassusOperator(const Compliance& compliance, const std::vector<ConstraintRow>& rows);
  int size() const { return static_cast<int>(rows_.size()); }
  double diagonal(int j) const { return diagonal_[j]; }
  // Column j of W (#rows), mm/N.
  const Eigen::VectorXd& column(int j);
  int columns_built() const { return columns_built_; }

 private:
  void build_diagonal();
  Eigen::VectorXd compliance_times_row(int j) const;  // C h_j^T (#3(P + k))
  std::unique_ptr<ExtendedCompliance> owned_;  // the second constructor's
  const ExtendedCompliance& compliance_;
  const std::vector<ConstraintRow>& rows_;
  Eigen::VectorXd diagonal_;
  std::vector<Eigen::VectorXd> columns_;
  std::vector<bool> built_;
  int columns_built_ = 0;
};

}  // namespace brainshift
