#include "core/corotational_fem.h"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include <cmath>
#include <stdexcept>
#include <string>

namespace brainshift {
namespace {

// Orthonormal frame of a tet from its first edge and first face (Nesme 2005):
// columns a = e1/|e1|, c = (a x e2)/|a x e2|, b = c x a. Returns false when undefined.
bool qr_frame(const Eigen::Vector3d& x0, const Eigen::Vector3d& x1, const Eigen::Vector3d& x2,
              Eigen::Matrix3d* frame) {
  const Eigen::Vector3d e1 = x1 - x0, e2 = x2 - x0;
  const double n1 = e1.norm();
  if (!(n1 > 1e-12)) return false;
  const Eigen::Vector3d a = e1 / n1;
  const Eigen::Vector3d cross = a.cross(e2);
  const double nc = cross.norm();
  if (!(nc > 1e-12 * std::max(1.0, e2.norm()))) return false;
  const Eigen::Vector3d c = cross / nc;
  frame->col(0) = a;
  frame->col(1) = c.cross(a);
  frame->col(2) = c;
  return true;
}

Matrix12d linear_tet_stiffness(const Eigen::Matrix<double, 4, 3>& x0, const Material& m) {
  Eigen::Matrix3d dm;
  for (int k = 0; k < 3; ++k) dm.col(k) = (x0.row(k + 1) - x0.row(0)).transpose();
  const double volume = std::abs(dm.determinant()) / 6.0;
  const Eigen::Matrix3d inv = dm.inverse();  // rows: gradients of barycentric coords 1..3
  Eigen::Matrix<double, 4, 3> grad;
  grad.row(1) = inv.row(0);
  grad.row(2) = inv.row(1);
  grad.row(3) = inv.row(2);
  grad.row(0) = -(grad.row(1) + grad.row(2) + grad.row(3));
  // Strain-displacement matrix B (6 x 12), Voigt order xx yy zz xy yz zx,
  // engineering shear strains.
  Eigen::Matrix<double, 6, 12> b = Eigen::Matrix<double, 6, 12>::Zero();
  for (int a = 0; a < 4; ++a) {
    const double gx = grad(a, 0), gy = grad(a, 1), gz = grad(a, 2);
    b(0, 3 * a) = gx;
    b(1, 3 * a + 1) = gy;
    b(2, 3 * a + 2) = gz;
    b(3, 3 * a) = gy, b(3, 3 * a + 1) = gx;
    b(4, 3 * a + 1) = gz, b(4, 3 * a + 2) = gy;
    b(5, 3 * a) = gz, b(5, 3 * a + 2) = gx;
  }
  const double e = m.youngs_modulus_n_per_mm2, nu = m.poisson_ratio;
  const double lambda = e * nu / ((1 + nu) * (1 - 2 * nu));
  const double mu = e / (2 * (1 + nu));
  Eigen::Matrix<double, 6, 6> d = Eigen::Matrix<double, 6, 6>::Zero();
  d.topLeftCorner<3, 3>().setConstant(lambda);
  d.topLeftCorner<3, 3>().diagonal().array() += 2 * mu;
  d.bottomRightCorner<3, 3>().diagonal().setConstant(mu);
  return volume * b.transpose() * d * b;
}

Eigen::Matrix<double, 4, 3> element_positions(const TetMesh& mesh, int t, const Positions& x) {
  Eigen::Matrix<double, 4, 3> p;
  for (int k = 0; k < 4; ++k) p.row(k) = x.row(mesh.tets(t, k));
  return p;
}

// The barrier's force is evaluated at this volume ratio or above (header).
constexpr double kBarrierSmallestRatio = 0.01;

// Adds the compression barrier's force f_a = kappa (J_min - J) / J dV/dx_a of tet t
// (header) when its volume ratio j is below j_min.
void add_barrier_forces(const TetMesh& mesh, int t, const Positions& x, double j, double j_min,
                        Eigen::VectorXd& forces_n) {
  const Material& m = mesh.materials[t];
  const double kappa = m.youngs_modulus_n_per_mm2 / (3 * (1 - 2 * m.poisson_ratio));
  const auto p = element_positions(mesh, t, x);
  // dV/dx of V = (p1 - p0) . ((p2 - p0) x (p3 - p0)) / 6 (the sign convention of signed_volume).
  const Eigen::Vector3d e1 = (p.row(1) - p.row(0)).transpose(), e2 = (p.row(2) - p.row(0)).transpose(),
                        e3 = (p.row(3) - p.row(0)).transpose();
  Eigen::Matrix<double, 4, 3> grad;
  grad.row(1) = e2.cross(e3).transpose() / 6;
  grad.row(2) = e3.cross(e1).transpose() / 6;
  grad.row(3) = e1.cross(e2).transpose() / 6;
  grad.row(0) = -(grad.row(1) + grad.row(2) + grad.row(3));
  const double scale = kappa * (j_min - j) / std::max(j, kBarrierSmallestRatio);
  for (int a = 0; a < 4; ++a) forces_n.segment<3>(3 * mesh.tets(t, a)) += scale * grad.row(a).transpose();
}

Eigen::SparseMatrix<double> assemble(const TetMesh& mesh, int dofs,
                                     const std::vector<Matrix12d>& element_matrices) {
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(static_cast<std::size_t>(mesh.tet_count()) * 144);
  for (int t = 0; t < mesh.tet_count(); ++t) {
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) {
        for (int i = 0; i < 3; ++i) {
          for (int j = 0; j < 3; ++j) {
            triplets.emplace_back(3 * mesh.tets(t, a) + i, 3 * mesh.tets(t, b) + j,
                                  element_matrices[t](3 * a + i, 3 * b + j));
          }
        }
      }
    }
  }
  Eigen::SparseMatrix<double> k(dofs, dofs);
  k.setFromTriplets(triplets.begin(), triplets.end());
  return k;
}

}  // namespace

CorotationalFem::CorotationalFem(const TetMesh& mesh) : mesh_(mesh) {
  mesh_.validate();
  element_stiffness_.resize(mesh_.tet_count());
  rest_frames_.resize(mesh_.tet_count());
  rest_volumes_.resize(mesh_.tet_count());
  for (int t = 0; t < mesh_.tet_count(); ++t) {
    rest_volumes_[t] = mesh_.signed_volume(t, mesh_.rest_positions_mm);
    const auto x0 = element_positions(mesh_, t, mesh_.rest_positions_mm);
    element_stiffness_[t] = linear_tet_stiffness(x0, mesh_.materials[t]);
    // validate() guarantees a non-degenerate rest tet, so the frame exists.
    qr_frame(x0.row(0).transpose(), x0.row(1).transpose(), x0.row(2).transpose(), &rest_frames_[t]);
  }
}

Eigen::Matrix3d CorotationalFem::element_rotation(int t, const Positions& x, bool* degenerate) const {
  Eigen::Matrix3d frame;
  const bool ok = qr_frame(x.row(mesh_.tets(t, 0)).transpose(), x.row(mesh_.tets(t, 1)).transpose(),
                           x.row(mesh_.tets(t, 2)).transpose(), &frame);
  if (degenerate) *degenerate = !ok;
  if (!ok) return Eigen::Matrix3d::Identity();
  return frame * rest_frames_[t].transpose();
}

ElementStateReport CorotationalFem::elastic_forces(const Positions& x, Eigen::VectorXd& forces_n,
                                                   std::vector<Eigen::Matrix3d>& rotations,
                                                   double barrier_volume_ratio) const {
  if (!(barrier_volume_ratio >= 0 && barrier_volume_ratio < 1)) {
    throw std::invalid_argument("compression barrier volume ratio " + std::to_string(barrier_volume_ratio) +
                                " is outside [0, 1)");
  }
  ElementStateReport report;
  forces_n = Eigen::VectorXd::Zero(dof_count());
  rotations.resize(mesh_.tet_count());
  for (int t = 0; t < mesh_.tet_count(); ++t) {
    bool degenerate = false;
    const Eigen::Matrix3d r = element_rotation(t, x, &degenerate);
    rotations[t] = r;
    report.degenerate_rotations += degenerate;
    const double volume_ratio = mesh_.signed_volume(t, x) / rest_volumes_[t];
    report.inverted_elements += volume_ratio <= 0;
    report.min_volume_ratio = std::min(report.min_volume_ratio, volume_ratio);
    if (volume_ratio < barrier_volume_ratio) {
      ++report.barrier_elements;
      add_barrier_forces(mesh_, t, x, volume_ratio, barrier_volume_ratio, forces_n);
    }
    Eigen::Matrix<double, 12, 1> unrotated;  // R^T x_e - x0_e
    for (int a = 0; a < 4; ++a) {
      const int n = mesh_.tets(t, a);
      unrotated.segment<3>(3 * a) =
          r.transpose() * x.row(n).transpose() - mesh_.rest_positions_mm.row(n).transpose();
    }
    const Eigen::Matrix<double, 12, 1> local = element_stiffness_[t] * unrotated;
    for (int a = 0; a < 4; ++a) {
      forces_n.segment<3>(3 * mesh_.tets(t, a)) -= r * local.segment<3>(3 * a);
    }
  }
  report.finite = forces_n.allFinite();
  return report;
}

Eigen::SparseMatrix<double> CorotationalFem::stiffness(const std::vector<Eigen::Matrix3d>& rotations) const {
  std::vector<Matrix12d> rotated(mesh_.tet_count());
  for (int t = 0; t < mesh_.tet_count(); ++t) {
    Matrix12d r = Matrix12d::Zero();
    for (int a = 0; a < 4; ++a) r.block<3, 3>(3 * a, 3 * a) = rotations[t];
    rotated[t] = r * element_stiffness_[t] * r.transpose();
  }
  return assemble(mesh_, dof_count(), rotated);
}

Eigen::SparseMatrix<double> CorotationalFem::rest_stiffness() const {
  return assemble(mesh_, dof_count(), element_stiffness_);
}

Eigen::VectorXd CorotationalFem::linear_elastic_forces(const Positions& x) const {
  return -(rest_stiffness() * (flatten(x) - flatten(mesh_.rest_positions_mm)));
}

Eigen::VectorXd lumped_body_forces(const TetMesh& mesh, const std::vector<Eigen::Vector3d>& density_n_per_mm3) {
  if (static_cast<int>(density_n_per_mm3.size()) != mesh.tet_count()) {
    throw std::invalid_argument("body force densities: " + std::to_string(density_n_per_mm3.size()) +
                                " given for " + std::to_string(mesh.tet_count()) + " tets");
  }
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * mesh.node_count());
  for (int t = 0; t < mesh.tet_count(); ++t) {
    const double v = std::abs(mesh.signed_volume(t, mesh.rest_positions_mm));
    for (int a = 0; a < 4; ++a) f.segment<3>(3 * mesh.tets(t, a)) += 0.25 * v * density_n_per_mm3[t];
  }
  return f;
}

Eigen::VectorXd flatten(const Positions& x) {
  return Eigen::Map<const Eigen::VectorXd>(x.data(), x.size());
}

Positions unflatten(const Eigen::VectorXd& v) {
  return Eigen::Map<const Positions>(v.data(), v.size() / 3, 3);
}

}  // namespace brainshift
