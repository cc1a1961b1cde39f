#include "core/compliance.h"

#include <algorithm>

namespace brainshift {

Compliance::Compliance(const SparseCholesky& k0, const Eigen::SparseMatrix<double>& j, int block_columns) {
  const Eigen::Index p3 = j.rows();
  c_.resize(p3, p3);
  const Eigen::SparseMatrix<double> jt = j.transpose();
  for (Eigen::Index start = 0; start < p3; start += block_columns) {
    const Eigen::Index width = std::min<Eigen::Index>(block_columns, p3 - start);
    const Eigen::MatrixXd rhs = Eigen::MatrixXd(jt.middleCols(start, width));
    const Eigen::MatrixXd y = k0.solve(rhs);       // K0^-1 J^T, #3N x width
    c_.middleCols(start, width) = (j * y).cast<float>();  // J K0^-1 J^T
  }
  // Exact symmetry (the two triangles differ by rounding only).
  c_ = (0.5f * (c_ + c_.transpose())).eval();
}

DelassusOperator::DelassusOperator(const Compliance& compliance, const std::vector<ConstraintRow>& rows)
    : compliance_(compliance), rows_(rows), diagonal_(rows.size()), columns_(rows.size()), built_(rows.size(), false) {
  const Eigen::MatrixXf& c = compliance_.matrix();
  for (std::size_t j = 0; j < rows_.size(); ++j) {
    const ConstraintRow& r = rows_[j];
    double w = 0;
    for (int a = 0; a < r.vertex_count; ++a) {
      for (int b = 0; b < r.vertex_count; ++b) {
        const Eigen::Matrix3d block = c.block<3, 3>(3 * r.vertices[a], 3 * r.vertices[b]).cast<double>();
        w += r.weights[a] * r.weights[b] * r.normal.dot(block * r.normal);
      }
    }
    diagonal_[j] = w;
  }
}

Eigen::VectorXd DelassusOperator::compliance_times_row(int j) const {
  const ConstraintRow& r = rows_[j];
  // Accumulated in float straight from the stored columns (no double copy of C).
  Eigen::VectorXf g = Eigen::VectorXf::Zero(compliance_.matrix().rows());
  for (int a = 0; a < r.vertex_count; ++a) {
    g.noalias() += compliance_.matrix().middleCols<3>(3 * r.vertices[a]) * (r.weights[a] * r.normal).cast<float>();
  }
  return g.cast<double>();
}

const Eigen::VectorXd& DelassusOperator::column(int j) {
  if (!built_[j]) {
    const Eigen::VectorXd g = compliance_times_row(j);
    Eigen::VectorXd col(size());
    for (int k = 0; k < size(); ++k) col[k] = rows_[k].dot(g);
    columns_[j] = std::move(col);
    built_[j] = true;
    ++columns_built_;
  }
  return columns_[j];
}

}  // namespace brainshift
