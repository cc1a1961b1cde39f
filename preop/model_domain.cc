#include "preop/model_domain.h"

#include "imaging/mask_components.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

namespace brainshift {
namespace {

Eigen::Vector3d voxel_centre(const LabelVolume& v, std::int64_t i, std::int64_t j, std::int64_t k) {
  const auto p = v.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
  return {p[0], p[1], p[2]};
}

std::vector<Eigen::Vector3d> voxels_with_label(const LabelVolume& v, int label) {
  std::vector<Eigen::Vector3d> points;
  for (std::int64_t k = 0; k < v.size[2]; ++k)
    for (std::int64_t j = 0; j < v.size[1]; ++j)
      for (std::int64_t i = 0; i < v.size[0]; ++i)
        if (v.at(i, j, k) == label) points.push_back(voxel_centre(v, i, j, k));
  return points;
}

Positions to_positions(const std::vector<Eigen::Vector3d>& points) {
  Positions p(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t r = 0; r < points.size(); ++r) p.row(static_cast<Eigen::Index>(r)) = points[r].transpose();
  return p;
}

void require_label(const std::vector<Eigen::Vector3d>& points, const std::string& name, int number) {
  if (points.empty()) {
    throw std::invalid_argument("label volume has no " + name + " voxel (label " + std::to_string(number) +
                                ", set labels." + name + " in the config if the segmentation numbers differ)");
  }
}

}  // namespace

ModelDomain select_model_domain(const LabelVolume& labels, const LabelParameters& numbers) {
  if (labels.voxel_count() <= 0 || static_cast<std::int64_t>(labels.voxels.size()) != labels.voxel_count()) {
    throw std::invalid_argument("label volume is empty or its voxel count does not match its size");
  }
  const auto falx = voxels_with_label(labels, numbers.falx);
  const auto tentorium = voxels_with_label(labels, numbers.tentorium);
  const auto tumor = voxels_with_label(labels, numbers.tumor);
  require_label(voxels_with_label(labels, numbers.brain), "brain", numbers.brain);
  require_label(tumor, "tumor", numbers.tumor);
  require_label(falx, "falx", numbers.falx);
  require_label(tentorium, "tentorium", numbers.tentorium);
  require_label(voxels_with_label(labels, numbers.brainstem), "brainstem", numbers.brainstem);

  ModelDomain domain;
  // Falx plane: centroid and the direction of least variance of the falx voxels.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : falx) centroid += p;
  centroid /= static_cast<double>(falx.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : falx) scatter += (p - centroid) * (p - centroid).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(scatter);
  if (eigen.eigenvalues()(1) <= 1e-6 * eigen.eigenvalues()(2)) {
    throw std::invalid_argument("falx voxels (label " + std::to_string(numbers.falx) +
                                ") lie on a line: cannot fit the midline plane");
  }
  domain.falx_plane.point_ras_mm = centroid;
  domain.falx_plane.normal = eigen.eigenvectors().col(0).normalized();
  Eigen::Vector3d tumor_centroid = Eigen::Vector3d::Zero();
  for (const auto& p : tumor) tumor_centroid += p;
  tumor_centroid /= static_cast<double>(tumor.size());
  if (domain.falx_plane.signed_distance_mm(tumor_centroid) < 0) domain.falx_plane.normal *= -1.0;
  domain.falx_points_mm = to_positions(falx);
  domain.tentorium_points_mm = to_positions(tentorium);

  // Model voxels: the codes on the tumor's side of the falx plane.
  Volume<std::uint8_t> code = make_volume<std::uint8_t>(labels.size, labels.X_ras_ijk, 0);
  for (std::int64_t k = 0; k < labels.size[2]; ++k) {
    for (std::int64_t j = 0; j < labels.size[1]; ++j) {
      for (std::int64_t i = 0; i < labels.size[0]; ++i) {
        const int l = labels.at(i, j, k);
        ModelSubdomain s = ModelSubdomain::kOutside;
        if (l == numbers.brain) s = ModelSubdomain::kBrain;
        else if (l == numbers.tumor) s = ModelSubdomain::kTumor;
        else if (l == numbers.brainstem) s = ModelSubdomain::kBrainstem;
        if (s == ModelSubdomain::kOutside) continue;
        if (domain.falx_plane.signed_distance_mm(voxel_centre(labels, i, j, k)) <= 0) continue;
        code.at(i, j, k) = static_cast<std::uint8_t>(s);
      }
    }
  }
  // The islands the cut leaves (each would be a mesh component of its own) are dropped.
  if (std::none_of(code.voxels.begin(), code.voxels.end(), [](std::uint8_t c) { return c != 0; })) {
    throw std::invalid_argument("no brain, tumor or brainstem voxel lies on the tumor's side of the falx plane");
  }
  const LargestComponent kept = largest_connected_component(code);
  domain.island_voxels = kept.removed_voxels;
  domain.islands = kept.components - 1;

  // Their counts and bounding box in index space.
  std::array<std::int64_t, 3> lo{labels.size[0], labels.size[1], labels.size[2]}, hi{-1, -1, -1};
  domain.tumor_min_ras_mm = Eigen::Vector3d::Constant(1e300);
  domain.tumor_max_ras_mm = Eigen::Vector3d::Constant(-1e300);
  for (std::int64_t k = 0; k < labels.size[2]; ++k) {
    for (std::int64_t j = 0; j < labels.size[1]; ++j) {
      for (std::int64_t i = 0; i < labels.size[0]; ++i) {
        std::uint8_t& c = code.at(i, j, k);
        if (!kept.mask.at(i, j, k)) c = 0;
        if (c == 0) continue;
        const std::array<std::int64_t, 3> ijk{i, j, k};
        for (int d = 0; d < 3; ++d) {
          lo[d] = std::min(lo[d], ijk[d]);
          hi[d] = std::max(hi[d], ijk[d]);
        }
        const auto s = static_cast<ModelSubdomain>(c);
        if (s == ModelSubdomain::kBrain) ++domain.brain_voxels;
        if (s == ModelSubdomain::kBrainstem) ++domain.brainstem_voxels;
        if (s == ModelSubdomain::kTumor) {
          const Eigen::Vector3d p = voxel_centre(labels, i, j, k);
          ++domain.tumor_voxels;
          domain.tumor_min_ras_mm = domain.tumor_min_ras_mm.cwiseMin(p);
          domain.tumor_max_ras_mm = domain.tumor_max_ras_mm.cwiseMax(p);
        }
      }
    }
  }
  if (domain.brain_voxels == 0) {
    throw std::invalid_argument("the tumor's hemisphere has no brain voxel (label " +
                                std::to_string(numbers.brain) + ") on its side of the falx plane");
  }
  if (domain.tumor_voxels == 0) {
    throw std::invalid_argument("the tumor (label " + std::to_string(numbers.tumor) +
                                ") does not touch the largest connected piece of its hemisphere");
  }
  if (domain.brainstem_voxels == 0) {
    throw std::invalid_argument("no brainstem voxel (label " + std::to_string(numbers.brainstem) +
                                ") on the tumor's side of the falx plane: the model could not be fixed");
  }

  // Crop with a 2-voxel empty margin (the mesher's domain must be closed inside the image).
  constexpr std::int64_t kMargin = 2;
  std::array<std::int64_t, 3> size{};
  for (int c = 0; c < 3; ++c) size[c] = hi[c] - lo[c] + 1 + 2 * kMargin;
  std::array<double, 16> X = labels.X_ras_ijk;
  const auto origin = labels.ras_of_index(static_cast<double>(lo[0] - kMargin), static_cast<double>(lo[1] - kMargin),
                                          static_cast<double>(lo[2] - kMargin));
  X[3] = origin[0];
  X[7] = origin[1];
  X[11] = origin[2];
  domain.subdomains = make_volume<std::uint8_t>(size, X, 0);
  for (std::int64_t k = lo[2]; k <= hi[2]; ++k)
    for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i)
        domain.subdomains.at(i - lo[0] + kMargin, j - lo[1] + kMargin, k - lo[2] + kMargin) =
            code.at(i, j, k);
  return domain;
}

}  // namespace brainshift
