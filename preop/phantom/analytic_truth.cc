#include "preop/phantom/analytic_truth.h"

#include "core/spatial_search.h"
#include "preop/phantom/label_numbers.h"
#include "preop/phantom/voxel_tet_mesh.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace brainshift {
namespace {

constexpr double kMaxGradient = 0.5;

// Centres of the voxels carrying `label`.
std::vector<Eigen::Vector3d> labelled_voxels(const LabelVolume& labels, std::uint16_t label) {
  std::vector<Eigen::Vector3d> points;
  for (std::int64_t k = 0; k < labels.size[2]; ++k)
    for (std::int64_t j = 0; j < labels.size[1]; ++j)
      for (std::int64_t i = 0; i < labels.size[0]; ++i) {
        if (labels.at(i, j, k) != label) continue;
        const auto p = labels.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        points.emplace_back(p[0], p[1], p[2]);
      }
  return points;
}

double attenuation(double distance_mm, double length_mm) {
  const double q = distance_mm / length_mm;
  return 1 - std::exp(-q * q);
}

}  // namespace

GroundTruth analytic_brain_shift(const Anatomy& anatomy, const Tumor& tumor, const GroundTruthOptions& mesh_options,
                                 const AnalyticTruthOptions& o, std::uint64_t seed) {
  if (!(o.amplitude_mm >= 0.5 && o.amplitude_mm <= 15) || !(o.depth_decay_mm > 0) || !(o.lateral_sigma_mm > 0) ||
      !(o.attenuation_mm > 0) || !(o.rotation_deg >= 0 && o.rotation_deg <= 5) || !(mesh_options.mesh_spacing_mm > 0) ||
      !(mesh_options.craniotomy_radius_mm > 0)) {
    throw std::invalid_argument("analytic truth options out of range (amplitude " + std::to_string(o.amplitude_mm) +
                                " mm in [0.5, 15], rotation " + std::to_string(o.rotation_deg) +
                                " deg in [0, 5], lengths > 0)");
  }
  const int side = tumor.centre_ras_mm[0] >= anatomy.midline_x_mm ? 1 : -1;
  auto voxel_mesh = std::make_unique<VoxelTetMesh>(anatomy, mesh_options.mesh_spacing_mm, side);
  const TetMesh& mesh = voxel_mesh->mesh();
  const Positions& x0 = mesh.rest_positions_mm;
  const TrueCraniotomy craniotomy =
      truth_surface(mesh, tumor, mesh_options.mesh_spacing_mm, mesh_options.craniotomy_radius_mm).craniotomy;
  const Eigen::Vector3d c(craniotomy.centre_ras_mm[0], craniotomy.centre_ras_mm[1], craniotomy.centre_ras_mm[2]);
  const Eigen::Vector3d n(craniotomy.outward_normal[0], craniotomy.outward_normal[1], craniotomy.outward_normal[2]);

  // The seeded rotation: an axis perpendicular to n and an angle in +-rotation_deg.
  std::mt19937_64 rng(seed ^ 0x616e616c79746963ULL);  // "analytic"
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> unit(-1, 1);
  Eigen::Vector3d axis(gauss(rng), gauss(rng), gauss(rng));
  axis -= axis.dot(n) * n;
  if (axis.norm() < 1e-9) axis = n.unitOrthogonal();
  axis.normalize();
  const double theta_rad = unit(rng) * o.rotation_deg * M_PI / 180;

  const std::vector<Eigen::Vector3d> tentorium = labelled_voxels(anatomy.labels, phantom_labels::kTentorium);
  const std::vector<Eigen::Vector3d> brainstem = labelled_voxels(anatomy.labels, phantom_labels::kBrainstem);
  std::unique_ptr<PointCloudIndex> tentorium_index, brainstem_index;
  if (!tentorium.empty()) tentorium_index = std::make_unique<PointCloudIndex>(tentorium);
  if (!brainstem.empty()) brainstem_index = std::make_unique<PointCloudIndex>(brainstem);
  const auto distance_to = [](const std::unique_ptr<PointCloudIndex>& index, const std::vector<Eigen::Vector3d>& points,
                              const Eigen::Vector3d& x) { return (points[index->k_nearest(x, 1)[0]] - x).norm(); };

  Positions x = x0;
  for (int v = 0; v < mesh.node_count(); ++v) {
    const Eigen::Vector3d p = x0.row(v).transpose();
    const Eigen::Vector3d rel = p - c;
    const double depth = std::max(0.0, -rel.dot(n));
    const double lateral = (rel - rel.dot(n) * n).norm();
    const Eigen::Vector3d sag = -o.amplitude_mm * std::exp(-depth / o.depth_decay_mm) *
                                std::exp(-lateral * lateral / (2 * o.lateral_sigma_mm * o.lateral_sigma_mm)) * n;
    const Eigen::Vector3d rotation = theta_rad * axis.cross(rel);
    double w = attenuation(std::abs(p.x() - anatomy.midline_x_mm), o.attenuation_mm);
    if (tentorium_index) w *= attenuation(distance_to(tentorium_index, tentorium, p), o.attenuation_mm);
    if (brainstem_index) w *= attenuation(distance_to(brainstem_index, brainstem, p), o.attenuation_mm);
    x.row(v) += (w * (sag + rotation)).transpose();
  }

  const DeformationCheck check = check_deformation(mesh, x);
  if (!(check.max_gradient_norm <= kMaxGradient) || !(check.min_jacobian > 0)) {
    throw std::invalid_argument("analytic truth: max ||grad u|| = " + std::to_string(check.max_gradient_norm) +
                                " (bound " + std::to_string(kMaxGradient) + "), min det(I + grad u) = " +
                                std::to_string(check.min_jacobian) + "; lower the amplitude or the rotation");
  }
  GroundTruthReport report;
  report.nodes = mesh.node_count();
  report.tets = mesh.tet_count();
  report.max_displacement_mm = (x - x0).rowwise().norm().maxCoeff();
  report.max_displacement_gradient = check.max_gradient_norm;
  return GroundTruth(std::move(voxel_mesh), std::move(x), craniotomy, report);
}

}  // namespace brainshift
