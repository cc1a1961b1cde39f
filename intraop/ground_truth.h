// Ground truth of a validation case (a `brainshift phantom` folder, or a user's own case
// with the same manifest roles), and the scoring of any forward displacement field
// against it by one path (intraop/landmark_metrics.h), whichever method made the field.
//   role "landmarks":   {"frame": "RAS", "units": "mm",
//                        "vessel":    {"before": [[x, y, z], ...], "after": [...]},
//                        "tumor":     {"before": [...], "after": [...]},
//                        "structure": {"before": [...], "after": [...]}}
//                       vessel and tumor rows are pairs; the structure's two sets are not
//                       (Table 6 pairs them by closest point).
//   role "vessel_tree": {"frame": "RAS", "units": "mm", "points_before": [...],
//                        "points_after": [...], "edges": [[i, j], ...], "radii_mm": [...]}
//                       the true vessel centrelines (for the §7.2.2 noise model, and the
//                       tree-in-view score below); points_before is optional, and when
//                       given pairs with points_after by row.
// Positions in patient RAS mm.
#pragma once

#include "core/geometry.h"
#include "core/skeleton_graph.h"
#include "core/volume.h"
#include "intraop/landmark_metrics.h"

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace brainshift {

// (Named CaseTruth, not GroundTruth: the phantom's simulated shift is brainshift::GroundTruth,
// preop/phantom/ground_truth_simulation.h, and both live in one program.)
struct CaseTruth {
  Positions vessel_before_mm, vessel_after_mm;
  Positions tumor_before_mm, tumor_after_mm;
  Positions structure_before_mm, structure_after_mm;
  SkeletonGraph vessel_tree_after;  // points_after + edges + radii (empty without the role)
  Positions vessel_tree_before_mm;   // points_before, the rows of vessel_tree_after (0 rows without)
};

// Throws std::runtime_error naming the file and the key when a file is missing or malformed
// (a landmark list that is empty, pair lists of different lengths, a point that is not 3
// finite numbers).
CaseTruth read_landmarks_json(const std::string& path);
void read_vessel_tree_json(const std::string& path, CaseTruth* truth);
// A tree in the format read_vessel_tree_json reads and `register --us-vessels` takes (RAS mm:
// points_after, edges, radii_mm when it has them). Throws std::runtime_error naming the file
// when it cannot be written.
void write_vessel_tree_json(const SkeletonGraph& tree, const std::string& path);

// The part of a tree whose points lie where the nearest voxel of a volume passes `keep`,
// edges between two kept points kept. By default the swept region of a US volume (voxels
// > 0): what a Doppler could have seen; with a Doppler volume and its threshold (>=), what
// it shows.
SkeletonGraph tree_inside_volume(const SkeletonGraph& tree, const ScalarVolume& us_volume,
                                 const std::function<bool(float)>& keep = [](float v) { return v > 0; });
// The rows of those points, ascending.
std::vector<int> points_inside_volume(const SkeletonGraph& tree, const ScalarVolume& us_volume,
                                      const std::function<bool(float)>& keep = [](float v) { return v > 0; });

struct FieldScore {
  LandmarkComparison vessel;
  LandmarkComparison tumor;
  StructurePairing structure_before;  // intraop structure vs the unmoved preop one
  StructurePairing structure_after;   // ... vs the preop one carried by the field
};

// field_mm: a forward field u (RAS components, mm) on any grid, sampled trilinearly;
// throws std::invalid_argument naming a landmark outside the field's grid.
FieldScore score_field(const CaseTruth& truth, const VectorVolume& field_mm);

// A field against the true forward field, densely: at the centre x of every voxel of the
// truth's grid whose label is one of `brain_labels` (labels on that same grid),
//   before(x) = |u_true(x)|,   after(x) = |u_true(x) - u(x)|,
// u sampled trilinearly; a voxel outside u's grid counts with u = 0 (an honest score for a
// field that covers less than the brain) and is counted in outside_field.
struct DenseFieldScore {
  int voxels = 0;
  int outside_field = 0;
  double before_mean_mm = 0;
  double after_mean_mm = 0;
  double after_p95_mm = 0;
  double after_max_mm = 0;
};
// How well an extracted vessel skeleton matches the true tree (issue 13's realism
// checks). Both are sampled every 0.5 mm along their edges; the edges counted are those
// whose two ends pass `inside`:
//   recall    = the fraction of the true length counted that lies within tolerance_mm of
//               the extracted skeleton (any of its edges),
//   precision = the fraction of the extracted length counted that lies within
//               tolerance_mm of the true tree (any of its edges).
struct SkeletonMatch {
  double true_length_mm = 0;
  double extracted_length_mm = 0;
  double recall = 0;
  double precision = 0;
};
SkeletonMatch match_skeleton(const SkeletonGraph& truth, const SkeletonGraph& extracted,
                             const std::function<bool(const Eigen::Vector3d&)>& inside, double tolerance_mm);

// The true tree's nodes in the US view, scored as landmarks (compare_landmarks): the nodes
// whose intraop position lies in the swept region of us_volume (points_inside_volume),
// before_i = |y_i - x_i| and after_i = |y_i - (x_i + u(x_i))| with x_i from points_before.
// The vessel landmarks are bifurcations within a radius of the craniotomy, many of them
// outside the US volume, where only the model's extrapolation moves them; this is the
// score where the vessel rows act. nullopt when the truth has no points_before or no node
// lies in the view. Throws what map_points throws (a node outside the field's grid).
std::optional<LandmarkComparison> score_tree_in_view(const CaseTruth& truth, const ScalarVolume& us_volume,
                                                     const VectorVolume& field_mm);

// Throws std::invalid_argument when the labels and the truth differ in grid size, or no
// voxel carries a brain label.
DenseFieldScore score_dense_field(const VectorVolume& true_field_mm, const LabelVolume& labels,
                                  const std::vector<int>& brain_labels, const VectorVolume& field_mm);

}  // namespace brainshift
