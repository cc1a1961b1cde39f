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
#pragma once

#include "core/constraints.h"
#include "core/sparse_cholesky.h"

#include <Eigen/Core>
#include <Eigen/SparseCore>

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

// W = H C H^T for a set of rows, with columns built on demand and cached.
class DelassusOperator {
 public:
  DelassusOperator(const Compliance& compliance, const std::vector<ConstraintRow>& rows);
  int size() const { return static_cast<int>(rows_.size()); }
  double diagonal(int j) const { return diagonal_[j]; }
  // Column j of W (#rows), mm/N.
  const Eigen::VectorXd& column(int j);
  int columns_built() const { return columns_built_; }

 private:
  Eigen::VectorXd compliance_times_row(int j) const;  // C h_j^T (#3P)
  const Compliance& compliance_;
  const std::vector<ConstraintRow>& rows_;
  Eigen::VectorXd diagonal_;
  std::vector<Eigen::VectorXd> columns_;
  std::vector<bool> built_;
  int columns_built_ = 0;
};

}  // namespace brainshift
