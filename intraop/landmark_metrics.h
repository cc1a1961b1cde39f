// Validation metrics of a brain-shift correction, as the paper reports them (§7.2,
// §7.3, §8.3; Tables 1, 5, 6). Points are patient RAS mm, one per row (#P x 3).
//
// Landmarks: preop landmarks x are carried by the forward field to x + u(x) (DESIGN.md §4)
// and compared with the true intraop landmarks of the same rows:
//   before_i = |y_i - x_i|,  after_i = |y_i - (x_i + u(x_i))|,
//   % of shift corrected = 100 (1 - mean(after) / mean(before))        (§8.3.1: "67%").
// Distance statistics: mean, sample standard deviation (n - 1 in the denominator, 0
// for a single distance) and maximum, "mean +- sd (max)" as in Tables 1, 3, 5.
//
// Structures (Table 6, §7.3.2): two point sets delineating one anatomical structure,
// the query set (the US delineation) and the reference set (the MR delineation, mapped
// by the field). Pairing rule, the paper's: every query point takes its nearest
// reference point (Euclidean, exact k-d tree search); when several query points take
// the same reference point only the closest of them keeps it (a tie goes to the lowest
// query row), the others stay unpaired. The statistics are over the kept pairs, and
// % associated = 100 kept / #query (100% = every US point has its own MR partner).
#pragma once

#include "core/geometry.h"
#include "core/tet_mesh.h"
#include "core/volume.h"

#include <Eigen/Core>

#include <functional>
#include <vector>

namespace brainshift {

struct DistanceStats {
  int count = 0;
  double mean_mm = 0;
  double sd_mm = 0;  // sample standard deviation (n - 1)
  double max_mm = 0;
};

// Throws std::invalid_argument on an empty list or a negative or non-finite distance.
DistanceStats distance_stats(const std::vector<double>& distances_mm);

// |a_i - b_i| per row; throws std::invalid_argument when the row counts differ.
std::vector<double> paired_distances(const Positions& a_mm, const Positions& b_mm);

// 100 (1 - after / before); throws std::invalid_argument when before <= 0.
double percent_shift_corrected(double mean_before_mm, double mean_after_mm);

// The forward displacement u(x) (mm) at a preop point x (mm).
using ForwardFieldFunction = std::function<Eigen::Vector3d(const Eigen::Vector3d& x_mm)>;

// x + u(x) for every row.
Positions map_points(const Positions& preop_mm, const ForwardFieldFunction& u);
// x + u(x) with u sampled trilinearly from a field on a grid (image_update's forward
// field). Near the mesh boundary the sampled field blends in the zero outside the model;
// prefer the mesh overload there. Throws std::invalid_argument naming the row and point
// of a landmark outside the field's box of voxel centres.
Positions map_points(const Positions& preop_mm, const VectorVolume& field_mm);
// x + u(x) with u interpolated exactly in the rest tet that contains x (or, outside the
// mesh, extrapolated from the nearest tet: core/barycentric_mapping.h).
Positions map_points(const Positions& preop_mm, const TetMesh& mesh, const Positions& deformed_positions_mm);

struct LandmarkComparison {
  std::vector<double> before_mm;  // per landmark
  std::vector<double> after_mm;
  DistanceStats before;
  DistanceStats after;
  double percent_shift_corrected = 0;
  // Residual of the best rigid motion taking the preop onto the true intraop landmarks
  // (Kabsch): a phantom whose shift this nearly removes does not test a non-rigid
  // method (DESIGN.md §6). count 0 with fewer than 3 landmarks.
  DistanceStats best_rigid_residual;
};

// preop_mm, intraop_true_mm, mapped_mm: the same rows, #L x 3. Throws
// std::invalid_argument on mismatched row counts, no landmarks, or no initial shift.
LandmarkComparison compare_landmarks(const Positions& preop_mm, const Positions& intraop_true_mm,
                                     const Positions& mapped_mm);

struct StructurePairing {
  std::vector<int> reference_of_query;  // per query row: the paired reference row, -1 if unpaired
  std::vector<double> distances_mm;     // per kept pair, in query row order
  DistanceStats stats;                  // over the kept pairs (count 0 when none)
  double percent_associated = 0;        // 100 kept / #query
};

// Throws std::invalid_argument on an empty set.
StructurePairing closest_point_unique_pairing(const Positions& query_mm, const Positions& reference_mm);

}  // namespace brainshift
