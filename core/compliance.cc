#include "core/compliance.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>

namespace brainshift {

Compliance::Compliance(const SparseCholesky& k0, const Eigen::SparseMatrix<double>& j, int block_columns) {
  const Eigen::Index p3 = j.rows();
  c_.resize(p3, p3);
  const Eigen::SparseMatrix<double> jt = j.transpose();
  if (block_columns <= 0) {
    const std::size_t column_bytes = sizeof(double) * static_cast<std::size_t>(std::max<Eigen::Index>(1, j.cols()));
    block_columns = static_cast<int>(std::max<std::size_t>(16, kBlockBytes / column_bytes));
  }
  for (Eigen::Index start = 0; start < p3; start += block_columns) {
    const Eigen::Index width = std::min<Eigen::Index>(block_columns, p3 - start);
    const Eigen::MatrixXd rhs = Eigen::MatrixXd(jt.middleCols(start, width));
    const Eigen::MatrixXd y = k0.solve(rhs);       // K0^-1 J^T, #3N x width
    c_.middleCols(start, width) = (j * y).cast<float>();  // J K0^-1 J^T
  }
  // Exact symmetry (the two triangles differ by rounding only).
  c_ = (0.5f * (c_ + c_.transpose())).eval();
}

ExtendedCompliance::ExtendedCompliance(const Compliance& base)
    : base_(&base), base_vertices_(base.vertex_count()), cross_(3 * base_vertices_, 0), nodal_(0, 0) {}

ExtendedCompliance::ExtendedCompliance(const Compliance& base, const SparseCholesky& k0,
                                       const Eigen::SparseMatrix<double>& j, std::vector<int> nodes,
                                       const Eigen::Vector3d& direction, const ExtendedCompliance* previous)
    : base_(&base), base_vertices_(base.vertex_count()), nodes_(std::move(nodes)), direction_(direction) {
  if (j.rows() != 3 * base_vertices_) {
    throw std::invalid_argument("extended compliance: the Jacobian has " + std::to_string(j.rows()) +
                                " rows for " + std::to_string(base_vertices_) + " collision vertices");
  }
  if (!(std::abs(direction.norm() - 1) < 1e-9)) {
    throw std::invalid_argument("extended compliance: the direction is not a unit vector (norm " +
                                std::to_string(direction.norm()) + ")");
  }
  if (previous && previous->base_ != base_) throw std::invalid_argument("extended compliance: another base");
  // Slot of each node in `previous` (-1: new), and the new nodes' columns to solve for.
  std::map<int, int> previous_slot;
  if (previous && previous->direction_ == direction_) {
    for (std::size_t s = 0; s < previous->nodes_.size(); ++s) previous_slot[previous->nodes_[s]] = static_cast<int>(s);
  }
  std::vector<int> old_slot(nodes_.size(), -1), new_column(nodes_.size(), -1);
  std::vector<int> fresh;  // slots of the new nodes
  for (std::size_t s = 0; s < nodes_.size(); ++s) {
    if (nodes_[s] < 0 || 3 * nodes_[s] + 2 >= j.cols()) {
      throw std::invalid_argument("extended compliance: node " + std::to_string(nodes_[s]) + " outside the mesh");
    }
    const auto it = previous_slot.find(nodes_[s]);
    if (it != previous_slot.end()) {
      old_slot[s] = it->second;
    } else {
      new_column[s] = static_cast<int>(fresh.size());
      fresh.push_back(static_cast<int>(s));
    }
  }
  solved_nodes_ = static_cast<int>(fresh.size());
  const Eigen::Index k = static_cast<Eigen::Index>(nodes_.size());
  cross_.resize(j.rows(), k);
  nodal_.resize(k, k);
  Eigen::MatrixXd y;  // K0^-1 E_d^T for the new nodes, #3N x (new nodes)
  Eigen::MatrixXd cross_new;
  if (!fresh.empty()) {
    Eigen::MatrixXd e_t = Eigen::MatrixXd::Zero(j.cols(), static_cast<Eigen::Index>(fresh.size()));
    for (std::size_t c = 0; c < fresh.size(); ++c) e_t.block<3, 1>(3 * nodes_[fresh[c]], c) = direction_;
    y = k0.solve(e_t);
    cross_new = j * y;
  }
  // Entry (s, t) of E_d Y: node s's motion along d under a unit load along d on node t.
  const auto along = [&](int s, int column) { return direction_.dot(y.block<3, 1>(3 * nodes_[s], column)); };
  for (std::size_t s = 0; s < nodes_.size(); ++s) {
    if (old_slot[s] >= 0) {
      cross_.col(s) = previous->cross_.col(old_slot[s]);
    } else {
      cross_.col(s) = cross_new.col(new_column[s]);
    }
    for (std::size_t t = 0; t < nodes_.size(); ++t) {
      if (new_column[t] >= 0) {
        nodal_(s, t) = along(static_cast<int>(s), new_column[t]);
      } else if (new_column[s] >= 0) {
        nodal_(s, t) = along(static_cast<int>(t), new_column[s]);  // symmetry
      } else {
        nodal_(s, t) = previous->nodal_(old_slot[s], old_slot[t]);
      }
    }
  }
  nodal_ = (0.5 * (nodal_ + nodal_.transpose())).eval();
}

Eigen::Matrix3d ExtendedCompliance::block(int a, int b) const {
  const int p = base_vertices_;
  if (a < p && b < p) return base_->matrix().block<3, 3>(3 * a, 3 * b).cast<double>();
  if (a < p) return cross_.block<3, 1>(3 * a, b - p) * direction_.transpose();
  if (b < p) return direction_ * cross_.block<3, 1>(3 * b, a - p).transpose();
  return nodal_(a - p, b - p) * direction_ * direction_.transpose();
}

void ExtendedCompliance::add_times(int a, const Eigen::Vector3d& v, Eigen::VectorXd& out) const {
  const int p = base_vertices_;
  const Eigen::Index k = nodal_.rows();
  // On the appended vertices, their motions along d (times d).
  if (a < p) {
    // Straight from the stored float columns (no double copy of C).
    out.head(3 * p) += (base_->matrix().middleCols<3>(3 * a) * v.cast<float>()).cast<double>();
    for (Eigen::Index s = 0; s < k; ++s) {
      out.segment<3>(3 * (p + s)) += cross_.block<3, 1>(3 * a, s).dot(v) * direction_;
    }
  } else {
    const double load = direction_.dot(v);
    out.head(3 * p).noalias() += load * cross_.col(a - p);
    for (Eigen::Index s = 0; s < k; ++s) out.segment<3>(3 * (p + s)) += load * nodal_(s, a - p) * direction_;
  }
}

DelassusOperator::DelassusOperator(const Compliance& compliance, const std::vector<ConstraintRow>& rows)
    : owned_(std::make_unique<ExtendedCompliance>(compliance)), compliance_(*owned_), rows_(rows) {
  build_diagonal();
}

DelassusOperator::DelassusOperator(const ExtendedCompliance& compliance, const std::vector<ConstraintRow>& rows)
    : compliance_(compliance), rows_(rows) {
  for (std::size_t j = 0; j < rows_.size(); ++j) {
    const ConstraintRow& r = rows_[j];
    for (int a = 0; a < r.vertex_count; ++a) {
      if (r.vertices[a] >= compliance_.base_vertex_count() && r.normal.cross(compliance_.direction()).norm() > 1e-9) {
        throw std::invalid_argument("Delassus operator: row " + std::to_string(j) + " acts on appended vertex " +
                                    std::to_string(r.vertices[a]) + " off the direction its compliance holds");
      }
    }
  }
  build_diagonal();
}

void DelassusOperator::build_diagonal() {
  diagonal_.resize(rows_.size());
  columns_.resize(rows_.size());
  built_.assign(rows_.size(), false);
  for (std::size_t j = 0; j < rows_.size(); ++j) {
    const ConstraintRow& r = rows_[j];
    double w = 0;
    for (int a = 0; a < r.vertex_count; ++a) {
      for (int b = 0; b < r.vertex_count; ++b) {
        w += r.weights[a] * r.weights[b] * r.normal.dot(compliance_.block(r.vertices[a], r.vertices[b]) * r.normal);
      }
    }
    diagonal_[j] = w;
  }
}

Eigen::VectorXd DelassusOperator::compliance_times_row(int j) const {
  const ConstraintRow& r = rows_[j];
  Eigen::VectorXd g = Eigen::VectorXd::Zero(3 * compliance_.vertex_count());
  for (int a = 0; a < r.vertex_count; ++a) compliance_.add_times(r.vertices[a], r.weights[a] * r.normal, g);
  return g;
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
