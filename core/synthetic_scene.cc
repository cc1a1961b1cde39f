#include "core/synthetic_scene.h"

#include "core/procedural_mesh.h"

#include <cmath>
#include <random>
#include <stdexcept>

namespace brainshift {
namespace {

const Eigen::Vector3d kRadiiMm(70, 85, 60);
constexpr double kSagSigmaMm = 30;
constexpr double kUsFieldOfViewMm = 40;   // US sees vessels within this distance of the craniotomy centre
constexpr double kCraniotomyRadiusMm = 22;

// Decimates points in order, keeping one whenever it lies at least `spacing_mm` from
// the last kept point (the points are polylines concatenated).
std::vector<int> decimate_along(const Positions& p, const std::vector<int>& candidates, double spacing_mm) {
  std::vector<int> kept;
  for (int i : candidates) {
    if (kept.empty() || (p.row(i) - p.row(kept.back())).norm() >= spacing_mm) kept.push_back(i);
  }
  return kept;
}

}  // namespace

Eigen::Vector3d synthetic_sag_mm(const Eigen::Vector3d& x, const Eigen::Vector3d& c, double sag_mm) {
  return -sag_mm * std::exp(-(x - c).squaredNorm() / (2 * kSagSigmaMm * kSagSigmaMm)) * Eigen::Vector3d::UnitZ();
}

SyntheticScene make_synthetic_scene(const SyntheticSceneOptions& o, const MaterialParameters& material) {
  SyntheticScene scene;
  BrainModel& m = scene.model;
  m.mesh = make_hemi_ellipsoid_mesh(kRadiiMm, o.fe_spacing_mm);
  const Eigen::Vector3d tumor_centre(35, 20, 15);
  constexpr double kTumorRadiusMm = 12;
  for (int t = 0; t < m.mesh.tet_count(); ++t) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 4; ++k) c += m.mesh.rest_positions_mm.row(m.mesh.tets(t, k)).transpose() / 4;
    if ((c - tumor_centre).norm() < kTumorRadiusMm) m.mesh.labels[t] = TissueLabel::kTumor;
  }
  apply_material_parameters(m.mesh, material);

  // Brainstem base: the lowest nodes near the midline.
  const double z_min = m.mesh.rest_positions_mm.col(2).minCoeff();
  for (int n = 0; n < m.mesh.node_count(); ++n) {
    const auto p = m.mesh.rest_positions_mm.row(n);
    if (p.z() < z_min + 1.5 * o.fe_spacing_mm && p.x() < 20 && std::abs(p.y()) < 20) {
      m.fixed_nodes.push_back(n);
    }
  }
  if (m.fixed_nodes.empty()) throw std::runtime_error("synthetic scene: no fixed node found");

  m.surface = o.surface_spacing_mm <= o.fe_spacing_mm
                  ? boundary_surface(m.mesh)
                  : boundary_surface(make_hemi_ellipsoid_mesh(kRadiiMm, o.surface_spacing_mm));
  const double z_top = kRadiiMm.z() * std::sqrt(1 - std::pow(35.0 / kRadiiMm.x(), 2));
  scene.craniotomy_centre_mm = Eigen::Vector3d(35, 0, z_top);
  const Eigen::Vector3d& c = scene.craniotomy_centre_mm;
  // Omega on the midline disc (the falx), away from its rim: a vertex is on the disc
  // when every triangle around it faces medially.
  std::vector<bool> on_disc(m.surface.vertices_mm.rows(), true);
  for (Eigen::Index f = 0; f < m.surface.triangles.rows(); ++f) {
    if (triangle_normal(m.surface.triangles, static_cast<int>(f), m.surface.vertices_mm).x() > -0.95) {
      for (int k = 0; k < 3; ++k) on_disc[m.surface.triangles(f, k)] = false;
    }
  }
  std::vector<int> open;
  for (int v = 0; v < m.surface.vertices_mm.rows(); ++v) {
    const Eigen::Vector3d p = m.surface.vertices_mm.row(v).transpose();
    if (on_disc[v]) m.omega_vertices.push_back(v);
    else m.psi_vertices.push_back(v);
    if ((p - c).norm() < kCraniotomyRadiusMm) open.push_back(v);
  }
  scene.targets.deactivated_dura_vertices = open;

  // Vessel tree: eight curved branches diving from under the craniotomy, 1 mm apart.
  std::vector<Eigen::Vector3d> points;
  std::vector<std::array<int, 2>> edges;
  constexpr int kBranches = 8, kBranchPoints = 36;
  for (int b = 0; b < kBranches; ++b) {
    const double angle = 2 * M_PI * b / kBranches;
    const Eigen::Vector3d start = c + Eigen::Vector3d(18 * std::cos(angle), 18 * std::sin(angle), -8);
    for (int s = 0; s < kBranchPoints; ++s) {
      const double depth = s;  // ~1 mm steps
      const Eigen::Vector3d p = start + Eigen::Vector3d(-0.4 * depth * std::cos(angle) + 3 * std::sin(0.2 * depth + b),
                                                        -0.4 * depth * std::sin(angle) + 3 * std::cos(0.15 * depth + b),
                                                        -0.8 * depth);
      if (s > 0) edges.push_back({static_cast<int>(points.size()) - 1, static_cast<int>(points.size())});
      points.push_back(p);
    }
  }
  m.vessels.points_mm.resize(points.size(), 3);
  for (std::size_t i = 0; i < points.size(); ++i) m.vessels.points_mm.row(i) = points[i].transpose();
  m.vessels.edges.resize(edges.size(), 2);
  for (std::size_t e = 0; e < edges.size(); ++e) m.vessels.edges.row(e) << edges[e][0], edges[e][1];

  // Ground truth and US data from the prescribed sag.
  scene.true_vessel_positions_mm = m.vessels.points_mm;
  for (Eigen::Index i = 0; i < m.vessels.points_mm.rows(); ++i) {
    scene.true_vessel_positions_mm.row(i) +=
        synthetic_sag_mm(m.vessels.points_mm.row(i).transpose(), c, o.sag_mm).transpose();
  }
  std::vector<int> seen;
  for (Eigen::Index i = 0; i < m.vessels.points_mm.rows(); ++i) {
    if ((m.vessels.points_mm.row(i).transpose() - c).norm() < kUsFieldOfViewMm) seen.push_back(static_cast<int>(i));
  }
  const std::vector<int> us = decimate_along(scene.true_vessel_positions_mm, seen, o.vessel_sampling_mm);
  std::mt19937 rng(o.seed);
  std::uniform_real_distribution<double> noise(-o.vessel_noise_mm, o.vessel_noise_mm);
  scene.targets.us_vessel_points_mm.resize(us.size(), 3);
  for (std::size_t k = 0; k < us.size(); ++k) {
    for (int a = 0; a < 3; ++a) scene.targets.us_vessel_points_mm(k, a) = scene.true_vessel_positions_mm(us[k], a) + noise(rng);
  }

  // Footprint: the sagged surface inside the craniotomy, facing up.
  std::vector<int> top;
  for (int v : open) {
    if (m.surface.vertices_mm(v, 2) > c.z() - 12) top.push_back(v);
  }
  Positions sagged(m.surface.vertices_mm.rows(), 3);
  for (Eigen::Index v = 0; v < sagged.rows(); ++v) {
    sagged.row(v) = m.surface.vertices_mm.row(v) +
                    synthetic_sag_mm(m.surface.vertices_mm.row(v).transpose(), c, o.sag_mm).transpose();
  }
  const std::vector<int> footprint = decimate_along(sagged, top, o.footprint_sampling_mm);
  scene.targets.footprint_mm.resize(footprint.size(), 3);
  for (std::size_t k = 0; k < footprint.size(); ++k) scene.targets.footprint_mm.row(k) = sagged.row(footprint[k]);
  return scene;
}

}  // namespace brainshift
