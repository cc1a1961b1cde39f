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
// (core/constraint_detection.h), not on stored collision vertices, and all along one
// direction d, the probe face's normal. ExtendedCompliance appends those k nodes as
// collision vertices P..P+k-1 that move along d only: with E_d = d^T on each node's DOFs,
//     C_ext = [J; E_d] K0^-1 [J; E_d]^T = [[C, J Y], [(J Y)^T, E_d Y]],  Y = K0^-1 E_d^T (#3N x k)
// by one block solve at each detection, of one right-hand side per node that the previous
// detection did not hold (three, for the full 3 x 3 blocks, cost three times as much:
// 0.89 s of a 3.86 s solve, means over the colin27 suite). Its 3 x 3 blocks with an appended vertex are those of
// the full extension projected on d, C_ext(a, b) d d^T: exact for every row whose normal
// on an appended vertex is +-d, the only rows DelassusOperator accepts there.
#pragma once

#include "core/constraints.h"
#include "core/sparse_cholesky.h"

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include <cstddef>
#include <memory>
#include <vector>

namespace brainshift {

class Compliance {
 public:
  Compliance() = default;
  // j: the mapping's Jacobian (#3P x #3N); block_columns: RHS per CHOLMOD solve, or 0:
  // as many as keep one dense #3N block under kBlockBytes.
  Compliance(const SparseCholesky& k0, const Eigen::SparseMatrix<double>& j, int block_columns = 0);
  // The size of one block of right-hand sides, and so of CHOLMOD's solution and workspace
  // of the same shape, under glibc's largest threshold for serving an allocation by a
  // fresh mmap (32 MiB): with the allocator policy of cli/main.cc the blocks are reused
  // from the heap. Fresh pages cost 60% of this precompute on our VMs (colin27, 1929
  // collision vertices: 13.4 s in 46 MB blocks of 384 columns, 4.9 s in 256 columns, reused).
  static constexpr std::size_t kBlockBytes = 24u << 20;
  explicit Compliance(Eigen::MatrixXf matrix) : c_(std::move(matrix)) {}

  int vertex_count() const { return static_cast<int>(c_.rows() / 3); }
  const Eigen::MatrixXf& matrix() const { return c_; }  // mm/N

 private:
  Eigen::MatrixXf c_;
};

// The stored compliance of the P collision vertices extended by k FE nodes moving along d.
class ExtendedCompliance {
 public:
  // No extra node.
  explicit ExtendedCompliance(const Compliance& base);
  // nodes: FE node indices, appended as collision vertices P, P+1, ...; direction: the
  // unit vector they move along; j: the mapping's Jacobian (#3P x #3N). With `previous`
  // (the same base and direction), the columns of nodes it already holds are copied from
  // it and only the new nodes' are solved for. Throws std::invalid_argument.
  ExtendedCompliance(const Compliance& base, const SparseCholesky& k0, const Eigen::SparseMatrix<double>& j,
                     std::vector<int> nodes, const Eigen::Vector3d& direction,
                     const ExtendedCompliance* previous = nullptr);
  int solved_nodes() const { return solved_nodes_; }  // nodes whose columns this one solved for

  int vertex_count() const { return base_vertices_ + static_cast<int>(nodes_.size()); }
  int base_vertex_count() const { return base_vertices_; }
  const std::vector<int>& nodes() const { return nodes_; }  // FE node of vertex P + s
  const Eigen::Vector3d& direction() const { return direction_; }
  // The 3 x 3 block (a, b) of C_ext, mm/N, projected on d where a or b is appended.
  Eigen::Matrix3d block(int a, int b) const;
  // Adds C_ext times the load v on vertex a (column block a of C_ext times v) to out
  // (#3(P + k)); on an appended vertex, out holds the motion along d (times d), and a load
  // on one counts by its component along d.
  void add_times(int a, const Eigen::Vector3d& v, Eigen::VectorXd& out) const;

 private:
  const Compliance* base_;
  int base_vertices_ = 0;
  std::vector<int> nodes_;
  Eigen::Vector3d direction_ = Eigen::Vector3d::UnitZ();
  int solved_nodes_ = 0;
  Eigen::MatrixXd cross_;  // J Y, #3P x k
  Eigen::MatrixXd nodal_;  // E_d Y, #k x k
};

// W = H C H^T for a set of rows, with columns built on demand and cached.
class DelassusOperator {
 public:
  // The compliance must outlive the operator. Throws std::invalid_argument when a row on an
  // appended vertex is not along the compliance's direction.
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
