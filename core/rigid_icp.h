// Rigid registration by trimmed ICP (Besl & McKay 1992 with least trimmed squares),
// the baseline of Reinertsen et al. 2014 as CustusX implements it, and the
// craniotomy detection of §5.2.4 (footprint to brain surface).
//
// For each LTS ratio r (default 0.4, 0.5, ..., 1.0): iterate closest points on the
// target (a curve set or a surface, exact via spatial_search), keep the closest
// r-fraction of pairs, fit the rigid motion minimizing their squared distances
// (Kabsch / SVD, det = +1), until the mean kept distance changes by less than
// tolerance_mm. Among the ratios keep the one whose mean closest distance over ALL
// source points is lowest (the trimmed mean would always favour the smallest ratio).
//
// Transforms map source coordinates into the target frame: p_target = R p_source + t.
#pragma once

#include "core/collision_models.h"
#include "core/geometry.h"

#include <Eigen/Core>

#include <functional>
#include <vector>

namespace brainshift {

struct RigidTransform {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return rotation * p + translation_mm; }
  Positions apply(const Positions& p) const;
  RigidTransform compose(const RigidTransform& inner) const;  // this * inner
  RigidTransform inverse() const;
};

// Least-squares rigid motion taking `source` rows onto `target` rows (Kabsch).
RigidTransform fit_rigid(const Positions& source, const Positions& target);

struct IcpOptions {
  std::vector<double> lts_ratios = {0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0};  // in (0, 1]
  int max_iterations = 100;
  double tolerance_mm = 1e-5;
};

struct IcpResult {
  RigidTransform transform;          // source -> target
  double lts_ratio = 1.0;            // the ratio kept
  double mean_distance_all_mm = 0;   // mean closest distance of all source points after the fit
  double mean_distance_kept_mm = 0;  // mean over the kept (trimmed) pairs
  int iterations = 0;                // of the kept ratio
};

// The closest point on the target to a point (mm).
using ClosestPointFunction = std::function<Eigen::Vector3d(const Eigen::Vector3d&)>;

// Throws std::invalid_argument on fewer than 3 source points or a ratio outside (0, 1].
IcpResult trimmed_icp(const Positions& source_mm, const ClosestPointFunction& closest_on_target,
                      const IcpOptions& options = {}, const RigidTransform& initial = {});

// Closest-point functions for the two targets the product uses.
ClosestPointFunction closest_on_curves(const VesselSkeleton& target);
ClosestPointFunction closest_on_surface(const SurfaceMesh& target);

}  // namespace brainshift
