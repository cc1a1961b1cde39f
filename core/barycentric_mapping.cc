#include "core/barycentric_mapping.h"

#include "core/spatial_search.h"

#include <Eigen/LU>

#include <algorithm>
#include <limits>

namespace brainshift {
namespace {

std::array<double, 4> barycentric_in_tet(const TetMesh& mesh, int t, const Eigen::Vector3d& p) {
  const auto& x = mesh.rest_positions_mm;
  const Eigen::Vector3d a = x.row(mesh.tets(t, 0)).transpose();
  Eigen::Matrix3d dm;
  for (int k = 0; k < 3; ++k) dm.col(k) = x.row(mesh.tets(t, k + 1)).transpose() - a;
  const Eigen::Vector3d w = dm.partialPivLu().solve(p - a);
  return {1 - w.sum(), w[0], w[1], w[2]};
}

// How far outside the tet a point is, in barycentric units (0 when inside).
double outside_measure(const std::array<double, 4>& w) {
  double m = 0;
  for (double wi : w) m = std::max(m, -wi);
  return m;
}

}  // namespace

BarycentricMapping::BarycentricMapping(const TetMesh& mesh, const Positions& points_mm) {
  std::vector<Eigen::Vector3d> centroids(mesh.tet_count());
  double max_radius_mm = 0;
  for (int t = 0; t < mesh.tet_count(); ++t) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) c += mesh.rest_positions_mm.row(mesh.tets(t, k)).transpose();
    centroids[t] = c / 4;
    for (int k = 0; k < 4; ++k) {
      max_radius_mm = std::max(max_radius_mm, (mesh.rest_positions_mm.row(mesh.tets(t, k)).transpose() - centroids[t]).norm());
    }
  }
  const PointCloudIndex index(std::move(centroids));
  attachments_.resize(points_mm.rows());
  nodes_.resize(points_mm.rows());
  constexpr double kInsideTolerance = 1e-10;
  for (Eigen::Index i = 0; i < points_mm.rows(); ++i) {
    const Eigen::Vector3d p = points_mm.row(i).transpose();
    BarycentricAttachment best;
    double best_outside = std::numeric_limits<double>::infinity();
    // A containing tet has its centroid within max_radius of p.
    for (int t : index.within(p, max_radius_mm)) {
      const auto w = barycentric_in_tet(mesh, t, p);
      const double o = outside_measure(w);
      if (o < best_outside) {
        best_outside = o;
        best = {t, w, o <= kInsideTolerance};
        if (best.inside) break;
      }
    }
    if (best.tet < 0 || !best.inside) {
      // Outside the mesh: among the nearest tets, the one that needs the least
      // extrapolation (smallest most-negative weight). A thin boundary tet next to the
      // point would give weights of large magnitude, which turn a millimetre of collision
      // motion into centimetres at its nodes.
      for (int t : index.k_nearest(p, 32)) {
        const auto w = barycentric_in_tet(mesh, t, p);
        const double o = outside_measure(w);
        if (o < best_outside) {
          best_outside = o;
          best = {t, w, false};  // keeps the unclamped weights: linear fields stay exact
        }
      }
    }
    attachments_[i] = best;
    for (int k = 0; k < 4; ++k) nodes_[i][k] = mesh.tets(best.tet, k);
  }
}

int BarycentricMapping::outside_count() const {
  return static_cast<int>(std::count_if(attachments_.begin(), attachments_.end(),
                                        [](const BarycentricAttachment& a) { return !a.inside; }));
}

Positions BarycentricMapping::apply(const Positions& node_positions) const {
  Positions out = Positions::Zero(point_count(), 3);
  for (int i = 0; i < point_count(); ++i) {
    for (int k = 0; k < 4; ++k) out.row(i) += attachments_[i].weights[k] * node_positions.row(nodes_[i][k]);
  }
  return out;
}

Eigen::SparseMatrix<double> BarycentricMapping::jacobian(int node_count) const {
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<std::size_t>(point_count()) * 12);
  for (int i = 0; i < point_count(); ++i) {
    for (int k = 0; k < 4; ++k) {
      for (int a = 0; a < 3; ++a) triplets.emplace_back(3 * i + a, 3 * nodes_[i][k] + a, attachments_[i].weights[k]);
    }
  }
  Eigen::SparseMatrix<double> j(3 * point_count(), 3 * node_count);
  j.setFromTriplets(triplets.begin(), triplets.end());
  return j;
}

Eigen::VectorXd BarycentricMapping::apply_transpose(const Eigen::VectorXd& collision_forces, int node_count) const {
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * node_count);
  for (int i = 0; i < point_count(); ++i) {
    for (int k = 0; k < 4; ++k) f.segment<3>(3 * nodes_[i][k]) += attachments_[i].weights[k] * collision_forces.segment<3>(3 * i);
  }
  return f;
}

}  // namespace brainshift
