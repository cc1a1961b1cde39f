#include "preop/phantom/ground_truth_simulation.h"

#include "core/corotational_fem.h"
#include "core/sparse_cholesky.h"
#include "core/spatial_search.h"
#include "preop/phantom/label_numbers.h"
#include "preop/phantom/seeding.h"

#include <Eigen/SparseCore>

#include <Eigen/LU>
#include <Eigen/SVD>

#include <algorithm>
#include <limits>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace brainshift {
namespace {

struct Wave {
  Eigen::Vector3d k;  // rad/mm
  double phase;
};

// Smooth random field of unit standard deviation (6 plane waves).
std::vector<Wave> stiffness_waves(double wavelength_mm, std::uint64_t seed) {
  std::mt19937_64 rng(derive_seed(seed, "ground-truth-stiffness"));
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<Wave> waves;
  for (int w = 0; w < 6; ++w) {
    const Eigen::Vector3d d = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
    const double lambda = wavelength_mm * (0.6 + 0.8 * uniform(rng));
    waves.push_back({2 * M_PI / lambda * d, 2 * M_PI * uniform(rng)});
  }
  return waves;
}

double field(const std::vector<Wave>& waves, const Eigen::Vector3d& x) {
  double f = 0;
  for (const auto& w : waves) f += std::cos(w.k.dot(x) + w.phase);
  return f * std::sqrt(2.0 / static_cast<double>(waves.size()));
}

}  // namespace

GroundTruth::GroundTruth(std::unique_ptr<VoxelTetMesh> mesh, Positions deformed_mm, TrueCraniotomy craniotomy,
                         GroundTruthReport report)
    : mesh_(std::move(mesh)), deformed_mm_(std::move(deformed_mm)), craniotomy_(craniotomy), report_(report) {}

Eigen::Vector3d GroundTruth::forward(const Eigen::Vector3d& p) const {
  if (mesh_->side() * (p.x() - mesh_->midline_x_mm()) < 0) return p;  // the other hemisphere
  const TetLocation loc = mesh_->locate(p);
  if (loc.tet < 0) return p;
  const auto& m = mesh_->mesh();
  Eigen::Vector3d u = Eigen::Vector3d::Zero();
  for (int a = 0; a < 4; ++a) {
    const int n = m.tets(loc.tet, a);
    u += loc.barycentric[a] * (deformed_mm_.row(n) - m.rest_positions_mm.row(n)).transpose();
  }
  return p + u;
}

std::array<double, 3> GroundTruth::forward(const std::array<double, 3>& p) const {
  const Eigen::Vector3d q = forward(Eigen::Vector3d(p[0], p[1], p[2]));
  return {q.x(), q.y(), q.z()};
}

VectorVolume GroundTruth::displacement_field(const std::array<std::int64_t, 3>& size,
                                             const std::array<double, 16>& X_ras_ijk) const {
  VectorVolume field = make_volume<std::array<float, 3>>(size, X_ras_ijk, {0.0f, 0.0f, 0.0f});
  // Only voxels within the mesh's bounding box (grown by two cells) can be near a tet.
  const auto& x0 = mesh_->mesh().rest_positions_mm;
  const Eigen::Vector3d lo = x0.colwise().minCoeff().transpose() - Eigen::Vector3d::Constant(2 * mesh_->spacing_mm());
  const Eigen::Vector3d hi = x0.colwise().maxCoeff().transpose() + Eigen::Vector3d::Constant(2 * mesh_->spacing_mm());
  for (std::int64_t k = 0; k < size[2]; ++k) {
    for (std::int64_t j = 0; j < size[1]; ++j) {
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const auto p = field.ras_of_index(double(i), double(j), double(k));
        const Eigen::Vector3d x(p[0], p[1], p[2]);
        if ((x.array() < lo.array()).any() || (x.array() > hi.array()).any()) continue;
        const Eigen::Vector3d u = forward(x) - x;
        field.at(i, j, k) = {static_cast<float>(u.x()), static_cast<float>(u.y()), static_cast<float>(u.z())};
      }
    }
  }
  return field;
}

GroundTruth::BackwardMap GroundTruth::backward_map(const std::array<std::int64_t, 3>& size,
                                                   const std::array<double, 16>& X) const {
  BackwardMap map;
  const std::size_t count = static_cast<std::size_t>(size[0] * size[1] * size[2]);
  map.rest_ras_mm.resize(count);
  map.inside.assign(count, 0);
  ScalarVolume grid;
  grid.size = size;
  grid.X_ras_ijk = X;
  for (std::int64_t k = 0; k < size[2]; ++k) {
    for (std::int64_t j = 0; j < size[1]; ++j) {
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const auto p = grid.ras_of_index(double(i), double(j), double(k));
        map.rest_ras_mm[grid.linear_index(i, j, k)] = {float(p[0]), float(p[1]), float(p[2])};
      }
    }
  }
  const auto& m = mesh_->mesh();
  for (int t = 0; t < m.tet_count(); ++t) {
    Eigen::Matrix<double, 3, 4> y;  // deformed corners in continuous index coordinates
    for (int a = 0; a < 4; ++a) {
      const auto q = index_of_ras(X, {deformed_mm_(m.tets(t, a), 0), deformed_mm_(m.tets(t, a), 1),
                                      deformed_mm_(m.tets(t, a), 2)});
      y.col(a) = Eigen::Vector3d(q[0], q[1], q[2]);
    }
    std::array<std::int64_t, 3> lo, hi;
    bool empty = false;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::ceil(y.row(a).minCoeff())));
      hi[a] = std::min<std::int64_t>(size[a] - 1, static_cast<std::int64_t>(std::floor(y.row(a).maxCoeff())));
      empty |= lo[a] > hi[a];
    }
    if (empty) continue;
    Eigen::Matrix3d e;
    for (int c = 0; c < 3; ++c) e.col(c) = y.col(c + 1) - y.col(0);
    if (std::abs(e.determinant()) < 1e-12) continue;
    const Eigen::Matrix3d e_inv = e.inverse();
    for (std::int64_t k = lo[2]; k <= hi[2]; ++k) {
      for (std::int64_t j = lo[1]; j <= hi[1]; ++j) {
        for (std::int64_t i = lo[0]; i <= hi[0]; ++i) {
          const Eigen::Vector3d w = e_inv * (Eigen::Vector3d(double(i), double(j), double(k)) - y.col(0));
          const double w0 = 1 - w.sum();
          if (w0 < -1e-9 || w.minCoeff() < -1e-9) continue;
          Eigen::Vector3d r = w0 * m.rest_positions_mm.row(m.tets(t, 0)).transpose();
          for (int c = 0; c < 3; ++c) r += w[c] * m.rest_positions_mm.row(m.tets(t, c + 1)).transpose();
          const std::size_t v = grid.linear_index(i, j, k);
          map.rest_ras_mm[v] = {float(r.x()), float(r.y()), float(r.z())};
          map.inside[v] = 1;
        }
      }
    }
  }
  return map;
}

TruthSurface truth_surface(const TetMesh& mesh, const Tumor& tumor, double spacing_mm, double craniotomy_radius_mm) {
  const auto& x0 = mesh.rest_positions_mm;
  const int n_nodes = mesh.node_count();
  TruthSurface s;
  // Surface nodes and their rest outward normals, smoothed over the staircase: the sum
  // of the area normals of the boundary faces whose centroid lies within 2.5 cells.
  const auto faces = boundary_faces(mesh);
  s.on_surface.assign(n_nodes, false);
  std::vector<Eigen::Vector3d> face_centroid, face_area_normal;
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d a = x0.row(faces(f, 0)), b = x0.row(faces(f, 1)), c = x0.row(faces(f, 2));
    face_centroid.push_back((a + b + c) / 3);
    face_area_normal.push_back(0.5 * (b - a).cross(c - a));
    for (int k = 0; k < 3; ++k) s.on_surface[faces(f, k)] = true;
  }
  const PointCloudIndex face_index(face_centroid);
  s.normal_sum = Positions::Zero(n_nodes, 3);
  for (int n = 0; n < n_nodes; ++n) {
    if (!s.on_surface[n]) continue;
    for (int f : face_index.within(x0.row(n).transpose(), 2.5 * spacing_mm)) {
      s.normal_sum.row(n) += face_area_normal[f].transpose();
    }
  }
  // The craniotomy: at the tumor's cortex point, normal = mean surface normal within 12 mm.
  s.craniotomy.centre_ras_mm = tumor.cortex_point_ras_mm;
  s.craniotomy.radius_mm = craniotomy_radius_mm;
  const Eigen::Vector3d centre(tumor.cortex_point_ras_mm[0], tumor.cortex_point_ras_mm[1], tumor.cortex_point_ras_mm[2]);
  Eigen::Vector3d n_c = Eigen::Vector3d::Zero();
  for (int n = 0; n < n_nodes; ++n) {
    if (s.on_surface[n] && (x0.row(n).transpose() - centre).norm() < 12) n_c += s.normal_sum.row(n).transpose();
  }
  if (n_c.norm() < 1e-12) n_c = Eigen::Vector3d(tumor.cortex_point_ras_mm[0] - tumor.centre_ras_mm[0],
                                                tumor.cortex_point_ras_mm[1] - tumor.centre_ras_mm[1],
                                                tumor.cortex_point_ras_mm[2] - tumor.centre_ras_mm[2]);
  n_c.normalize();
  s.craniotomy.outward_normal = {n_c.x(), n_c.y(), n_c.z()};
  return s;
}

DeformationCheck check_deformation(const TetMesh& mesh, const Positions& deformed_mm) {
  DeformationCheck c;
  for (int t = 0; t < mesh.tet_count(); ++t) {
    Eigen::Matrix3d dm, du;
    for (int k = 0; k < 3; ++k) {
      dm.col(k) = (mesh.rest_positions_mm.row(mesh.tets(t, k + 1)) - mesh.rest_positions_mm.row(mesh.tets(t, 0))).transpose();
      du.col(k) = (deformed_mm.row(mesh.tets(t, k + 1)) - deformed_mm.row(mesh.tets(t, 0))).transpose() - dm.col(k);
    }
    const Eigen::Matrix3d grad = du * dm.inverse();
    const double norm = Eigen::JacobiSVD<Eigen::Matrix3d>(grad).singularValues()[0];
    c.max_gradient_norm = std::max(c.max_gradient_norm, norm);
    c.min_jacobian = std::min(c.min_jacobian, (Eigen::Matrix3d::Identity() + grad).determinant());
  }
  return c;
}

GroundTruth simulate_brain_shift(const Anatomy& anatomy, const Tumor& tumor, const GroundTruthOptions& o,
                                 std::uint64_t seed) {
  if (!(o.mesh_spacing_mm > 0) || !(o.brain_youngs_n_per_mm2 > 0) || !(o.tumor_youngs_n_per_mm2 > 0) ||
      !(o.poisson_ratio > 0 && o.poisson_ratio < 0.5) || !(o.stiffness_perturbation >= 0 && o.stiffness_perturbation <= 0.9) ||
      !(o.stiffness_wavelength_mm > 0) || !(o.rho_g_n_per_mm3 >= 0) || !(o.craniotomy_radius_mm > 0) ||
      !(o.contact_stiffness_factor > 0) || !(o.fixed_base_mm > 0) || !(o.amplitude_mm >= 0 && o.amplitude_mm <= 20)) {
    throw std::invalid_argument("ground-truth options out of range (spacing " + std::to_string(o.mesh_spacing_mm) +
                                " mm, E " + std::to_string(o.brain_youngs_n_per_mm2) + " N/mm^2, nu " +
                                std::to_string(o.poisson_ratio) + ", perturbation " +
                                std::to_string(o.stiffness_perturbation) + ")");
  }
  const int side = tumor.centre_ras_mm[0] >= anatomy.midline_x_mm ? 1 : -1;
  auto voxel_mesh = std::make_unique<VoxelTetMesh>(anatomy, o.mesh_spacing_mm, side);
  TetMesh& mesh = voxel_mesh->mesh();
  const auto& x0 = mesh.rest_positions_mm;
  const int n_nodes = mesh.node_count();

  // Perturbed materials.
  const auto waves = stiffness_waves(o.stiffness_wavelength_mm, seed);
  for (int t = 0; t < mesh.tet_count(); ++t) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int a = 0; a < 4; ++a) c += 0.25 * x0.row(mesh.tets(t, a)).transpose();
    const double e0 = mesh.labels[t] == TissueLabel::kTumor ? o.tumor_youngs_n_per_mm2 : o.brain_youngs_n_per_mm2;
    mesh.materials[t] = {e0 * (1 + o.stiffness_perturbation * std::clamp(field(waves, c), -1.0, 1.0)), o.poisson_ratio};
  }

  const TruthSurface surface = truth_surface(mesh, tumor, o.mesh_spacing_mm, o.craniotomy_radius_mm);
  const std::vector<bool>& on_surface = surface.on_surface;
  Positions normal = surface.normal_sum;
  const TrueCraniotomy& craniotomy = surface.craniotomy;
  const Eigen::Vector3d centre(craniotomy.centre_ras_mm[0], craniotomy.centre_ras_mm[1], craniotomy.centre_ras_mm[2]);
  const Eigen::Vector3d n_c(craniotomy.outward_normal[0], craniotomy.outward_normal[1], craniotomy.outward_normal[2]);

  // Fixed base: brainstem nodes near its lowest point (else the lowest nodes of the mesh).
  std::vector<bool> in_brainstem(n_nodes, false);
  for (int t = 0; t < mesh.tet_count(); ++t) {
    if (voxel_mesh->tet_phantom_labels()[t] != phantom_labels::kBrainstem) continue;
    for (int a = 0; a < 4; ++a) in_brainstem[mesh.tets(t, a)] = true;
  }
  const bool has_brainstem = std::find(in_brainstem.begin(), in_brainstem.end(), true) != in_brainstem.end();
  double z_min = std::numeric_limits<double>::infinity();
  for (int n = 0; n < n_nodes; ++n) {
    if (!has_brainstem || in_brainstem[n]) z_min = std::min(z_min, x0(n, 2));
  }
  std::vector<int> fixed;
  std::vector<bool> is_fixed(n_nodes, false);
  for (int n = 0; n < n_nodes; ++n) {
    if ((!has_brainstem || in_brainstem[n]) && x0(n, 2) <= z_min + o.fixed_base_mm) {
      fixed.push_back(n);
      is_fixed[n] = true;
    }
  }
  std::vector<int> contact;
  for (int n = 0; n < n_nodes; ++n) {
    if (!on_surface[n] || is_fixed[n]) continue;
    // Under the craniotomy the dura is open, except the falx on the midline face.
    const bool on_midline = std::abs(x0(n, 0) - anatomy.midline_x_mm) < 1e-6 * o.mesh_spacing_mm;
    if (!on_midline && (x0.row(n).transpose() - centre).norm() <= o.craniotomy_radius_mm) continue;
    normal.row(n).normalize();
    contact.push_back(n);
  }

  // Buoyancy-loss body forces.
  std::vector<Eigen::Vector3d> density(mesh.tet_count());
  for (int t = 0; t < mesh.tet_count(); ++t) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int a = 0; a < 4; ++a) c += 0.25 * x0.row(mesh.tets(t, a)).transpose();
    const double height = (c - centre).dot(n_c);
    const double w = std::clamp((height + o.drain_depth_mm) / 5.0 + 0.5, 0.0, 1.0);
    density[t] = -o.rho_g_n_per_mm3 * w * n_c;
  }
  const Eigen::VectorXd f_ext = lumped_body_forces(mesh, density);

  const double k_contact = o.contact_stiffness_factor * o.brain_youngs_n_per_mm2 * o.mesh_spacing_mm;
  GroundTruthReport report;
  report.nodes = n_nodes;
  report.tets = mesh.tet_count();
  report.fixed_nodes = static_cast<int>(fixed.size());
  report.contact_nodes = static_cast<int>(contact.size());
  std::vector<bool> fixed_dof(3 * n_nodes, false);
  for (int n : fixed) fixed_dof[3 * n] = fixed_dof[3 * n + 1] = fixed_dof[3 * n + 2] = true;

  // K0 plus the tether springs k m m^T. Every cell is the same cube cut the same way, so
  // tet t has the stiffness E_t K_ref[t mod 6] of the first cell's tet with E = 1 (K is
  // linear in E at fixed nu): six element matrices instead of one per tet.
  const Eigen::SparseMatrix<double> tangent = [&] {
    std::vector<Matrix12d> reference(6);
    {
      TetMesh compact;
      std::vector<int> local(n_nodes, -1);
      std::vector<Eigen::Vector3d> nodes;
      compact.tets.resize(6, 4);
      for (int t = 0; t < 6; ++t) {
        for (int a = 0; a < 4; ++a) {
          int& id = local[mesh.tets(t, a)];
          if (id < 0) id = static_cast<int>(nodes.size()), nodes.push_back(x0.row(mesh.tets(t, a)).transpose());
          compact.tets(t, a) = id;
        }
      }
      compact.rest_positions_mm.resize(static_cast<Eigen::Index>(nodes.size()), 3);
      for (std::size_t n = 0; n < nodes.size(); ++n) compact.rest_positions_mm.row(n) = nodes[n].transpose();
      compact.labels.assign(6, TissueLabel::kBrain);
      compact.materials.assign(6, Material{1.0, o.poisson_ratio});
      const CorotationalFem reference_fem(compact);
      for (int t = 0; t < 6; ++t) reference[t] = reference_fem.element_stiffness(t);
    }
    Eigen::SparseMatrix<double> k(3 * n_nodes, 3 * n_nodes);
    k.reserve(Eigen::VectorXi::Constant(3 * n_nodes, 81));
    for (int t = 0; t < mesh.tet_count(); ++t) {
      const Matrix12d& ke = reference[t % 6];
      const double e = mesh.materials[t].youngs_modulus_n_per_mm2;
      for (int a = 0; a < 4; ++a) {
        for (int b = 0; b < 4; ++b) {
          for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
              k.coeffRef(3 * mesh.tets(t, a) + i, 3 * mesh.tets(t, b) + j) += e * ke(3 * a + i, 3 * b + j);
            }
          }
        }
      }
    }
    for (int n : contact) {
      const Eigen::Vector3d m = normal.row(n).transpose();
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) k.coeffRef(3 * n + i, 3 * n + j) += k_contact * m[i] * m[j];
      }
    }
    k.makeCompressed();
    return k;
  }();
  const SparseCholesky factor(tangent, fixed);

  // Small-strain linear elasticity: (K0 + S) u = f_ext, one direct solve.
  const Eigen::VectorXd u = factor.solve(f_ext);
  Eigen::VectorXd r = f_ext - tangent * u;
  for (Eigen::Index d = 0; d < r.size(); ++d) {
    if (fixed_dof[d]) r[d] = 0;
  }
  report.relative_residual = f_ext.norm() > 0 ? r.norm() / f_ext.norm() : 0;
  // Linear elasticity: a load scaled by s moves every node s times as far, so a set
  // amplitude scales the solution instead of the load.
  const double natural_max_mm = unflatten(u).rowwise().norm().maxCoeff();
  const double scale = o.amplitude_mm > 0 && natural_max_mm > 0 ? o.amplitude_mm / natural_max_mm : 1.0;
  Positions x = x0 + scale * unflatten(u);
  for (int t = 0; t < mesh.tet_count(); ++t) report.inverted_elements += mesh.signed_volume(t, x) <= 0;
  report.max_displacement_mm = (x - x0).rowwise().norm().maxCoeff();
  report.max_displacement_gradient = check_deformation(mesh, x).max_gradient_norm;
  return GroundTruth(std::move(voxel_mesh), std::move(x), craniotomy, report);
}

}  // namespace brainshift
