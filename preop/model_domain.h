// The part of the segmentation that becomes the FE model (§5.1.1-5.1.3).
//
// The model covers the hemisphere that holds the tumor: brain and tumor voxels, and the
// brainstem voxels, on the tumor's side of the falx plane, and of those the largest
// face-connected piece (imaging/mask_components.h); the cerebellum, falx and tentorium
// are not tissue. The falx plane is the least-squares plane of the falx
// voxels, oriented towards the tumor. Positions in patient RAS mm.
//
// Output: a subdomain volume (codes below) cropped to the model with a margin, for the
// mesher, and the falx/tentorium voxel centres for the boundary conditions.
#pragma once

#include "core/geometry.h"
#include "core/parameters.h"
#include "core/volume.h"

#include <Eigen/Core>

#include <cstdint>

namespace brainshift {

// Codes of ModelDomain::subdomains (the mesher's subdomain indices).
enum class ModelSubdomain : std::uint8_t { kOutside = 0, kBrain = 1, kTumor = 2, kBrainstem = 3 };

struct Plane {
  Eigen::Vector3d point_ras_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitX();  // unit, towards the model's side
  double signed_distance_mm(const Eigen::Vector3d& p_ras) const { return normal.dot(p_ras - point_ras_mm); }
};

struct ModelDomain {
  Volume<std::uint8_t> subdomains;  // ModelSubdomain codes, cropped, 2-voxel empty margin
  Plane falx_plane;
  Positions falx_points_mm;         // #F x 3 falx voxel centres (all of them)
  Positions tentorium_points_mm;    // #T x 3 tentorium voxel centres
  Eigen::Vector3d tumor_min_ras_mm = Eigen::Vector3d::Zero();  // tumor bounding box (voxel centres)
  Eigen::Vector3d tumor_max_ras_mm = Eigen::Vector3d::Zero();
  std::int64_t brain_voxels = 0, tumor_voxels = 0, brainstem_voxels = 0;
  std::int64_t islands = 0, island_voxels = 0;  // pieces the falx-plane cut detaches, dropped
};

// Throws std::invalid_argument naming the problem: a label number with no voxel (brain,
// tumor, falx, tentorium, brainstem), a degenerate falx, an empty hemisphere.
ModelDomain select_model_domain(const LabelVolume& labels, const LabelParameters& numbers);

}  // namespace brainshift
