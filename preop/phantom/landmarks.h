// The ground-truth landmarks of a phantom case (issue 4; paper §7.2.1, Tables 1, 5 and 6),
// in their rest (preoperative) positions; ground_truth_simulation.h's forward map carries
// them to their intraoperative positions.
//   vessel      bifurcations of the vascular tree (nodes of degree >= 3) within
//               region_radius_mm of the craniotomy centre, up to vessel_count of them
//               spread by farthest-point sampling from the one nearest the craniotomy
//               (the paper's seven vessel landmarks sit on bifurcations seen by the US);
//   tumor       tumor_count points on the tumor surface along a Fibonacci sphere of
//               directions (the paper's 33 uniform tumor-surface landmarks);
//   structure   a sulcus near the craniotomy for Table 6: the largest 26-connected set of
//               CSF voxels (label kBrain, T1 below the anatomy's CSF threshold) within
//               region_radius_mm of the craniotomy centre, as voxel centres (RAS mm).
// And the rigid floor: the least-squares rigid motion T (Kabsch) of the vessel landmark
// pairs, the best that any rigid vessel registration (the Reinertsen 2014 baseline) can
// reach, and the mean residuals |after - T(before)| of the vessel and of the tumor
// landmarks under it. For reference also the tumor residual under the rigid motion of
// all vessel and tumor pairs together, each group weighted equally (a rigid fit that saw
// the tumor, which no registration does).
#pragma once

#include "core/skeleton_graph.h"
#include "preop/phantom/anatomy.h"
#include "preop/phantom/tumor.h"

#include <array>
#include <vector>

namespace brainshift {

using PointList = std::vector<std::array<double, 3>>;  // RAS mm

struct LandmarkOptions {
  int vessel_count = 10;         // >= 1
  int tumor_count = 33;          // >= 4
  double region_radius_mm = 40;  // > 0, around the craniotomy centre
};

struct Landmarks {
  PointList vessel, tumor, structure;  // rest positions, RAS mm
};

// Throws std::invalid_argument on bad options, std::runtime_error when the tree has no
// bifurcation in the region or no CSF voxel lies in it.
Landmarks pick_landmarks(const Anatomy& anatomy, const Tumor& tumor, const SkeletonGraph& tree,
                         const std::array<double, 3>& craniotomy_centre_ras_mm, const LandmarkOptions& options);

// Mean Euclidean distance between paired points (mm); throws on a size mismatch or empty.
double mean_distance_mm(const PointList& a, const PointList& b);

struct RigidFloor {
  double initial_vessel_mm = 0, initial_tumor_mm = 0;        // mean |after - before|
  double best_rigid_vessel_mm = 0, best_rigid_tumor_mm = 0;  // mean |after - T(before)|, T fit to the vessels
  double joint_rigid_tumor_mm = 0;                           // same, T fit to vessels and tumor
};

// The rigid floor of the landmark pairs (see the header comment).
RigidFloor rigid_floor(const PointList& vessel_before, const PointList& vessel_after, const PointList& tumor_before,
                       const PointList& tumor_after);

}  // namespace brainshift
