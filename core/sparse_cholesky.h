// Factorization of the rest stiffness K0 with fixed (Dirichlet) nodes, by CHOLMOD's
// supernodal Cholesky (SuiteSparse, on OpenBLAS): 18x faster than Eigen's simplicial
// LDLT on a 4 mm brain mesh (DESIGN.md §8).
//
// Fixed nodes are eliminated by replacing their rows and columns with the identity
// and zeroing their right-hand side, so solve() returns exactly 0 on fixed DOFs and
// the factor stays symmetric positive definite. K0 without any fixed node is singular
// (six rigid-body modes) and refused.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <memory>
#include <vector>

namespace brainshift {

class SparseCholesky {
 public:
  // k: 3N x 3N symmetric stiffness (N/mm); fixed_nodes: node indices. Throws
  // std::invalid_argument on an empty fixed set or an index out of range, and
  // std::runtime_error when the factorization fails (matrix not positive definite).
  SparseCholesky(const Eigen::SparseMatrix<double>& k, const std::vector<int>& fixed_nodes);
  ~SparseCholesky();

  int dof_count() const { return static_cast<int>(fixed_dof_.size()); }
  bool is_fixed_dof(int dof) const { return fixed_dof_[dof]; }

  // x = K^-1 b with x = 0 on fixed DOFs; b may have several columns.
  Eigen::MatrixXd solve(const Eigen::MatrixXd& b) const;
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::vector<bool> fixed_dof_;
};

}  // namespace brainshift
