#include "core/sparse_cholesky.h"

#include <Eigen/CholmodSupport>

#include <stdexcept>
#include <string>

namespace brainshift {

struct SparseCholesky::Impl {
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> llt;
};

SparseCholesky::SparseCholesky(const Eigen::SparseMatrix<double>& k, const std::vector<int>& fixed_nodes)
    : impl_(std::make_unique<Impl>()), fixed_dof_(k.rows(), false) {
  if (k.rows() != k.cols() || k.rows() % 3 != 0) {
    throw std::invalid_argument("stiffness matrix is " + std::to_string(k.rows()) + " x " +
                                std::to_string(k.cols()) + ", expected 3N x 3N");
  }
  if (fixed_nodes.empty()) {
    throw std::invalid_argument("no fixed node: the stiffness is singular (6 rigid-body modes)");
  }
  for (int n : fixed_nodes) {
    if (n < 0 || 3 * n >= k.rows()) {
      throw std::invalid_argument("fixed node " + std::to_string(n) + " outside [0, " +
                                  std::to_string(k.rows() / 3) + ")");
    }
    for (int a = 0; a < 3; ++a) fixed_dof_[3 * n + a] = true;
  }
  Eigen::SparseMatrix<double> reduced = k;
  for (int col = 0; col < reduced.outerSize(); ++col) {
    for (Eigen::SparseMatrix<double>::InnerIterator it(reduced, col); it; ++it) {
      if (fixed_dof_[it.row()] || fixed_dof_[it.col()]) it.valueRef() = it.row() == it.col() ? 1.0 : 0.0;
    }
  }
  reduced.prune(0.0);
  impl_->llt.compute(reduced);
  if (impl_->llt.info() != Eigen::Success) {
    throw std::runtime_error("Cholesky factorization of the stiffness failed: the matrix is not positive "
                             "definite (disconnected parts or too few fixed nodes?)");
  }
}

SparseCholesky::~SparseCholesky() = default;

Eigen::MatrixXd SparseCholesky::solve(const Eigen::MatrixXd& b) const {
  Eigen::MatrixXd rhs = b;
  for (int d = 0; d < dof_count(); ++d) {
    if (fixed_dof_[d]) rhs.row(d).setZero();
  }
  Eigen::MatrixXd x = impl_->llt.solve(rhs);
  for (int d = 0; d < dof_count(); ++d) {
    if (fixed_dof_[d]) x.row(d).setZero();
  }
  return x;
}

Eigen::VectorXd SparseCholesky::solve(const Eigen::VectorXd& b) const {
  return solve(Eigen::MatrixXd(b)).col(0);
}

}  // namespace brainshift
