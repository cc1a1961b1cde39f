// The noise model of paper §7.2.2 for the robustness grid (Fig. 12): from a true skeleton
// sampled at about 1 mm (the deformed true vessel tree, so that the grid isolates the
// registration from the extraction) make a synthetic US skeleton, in three steps:
//   1. perturbation  every node moves by an independent uniform offset in
//                    [-perturbation_mm, +perturbation_mm] per axis;
//   2. removal       until removed_percent of the nodes are gone: pick a random remaining
//                    node and remove it with its 1st..neighbour_levels-th level neighbours
//                    (breadth first, stopping exactly at the target count);
//   3. addition      until added_percent of the remaining node count is added: spurious
//                    vessels of N points (N uniform in [spur_min_points, spur_max_points],
//                    cut at the target), origin o at a distance in [spur_min_distance_mm,
//                    spur_max_distance_mm] from the closest point of the input skeleton,
//                    direction v0 parallel to the closest vessel (its edge tangent there),
//                    built by eq. 26: p_i = p_{i-1} + step v_{i-1}, v_i = normalize(v_{i-1}
//                    + drift g_i), g_i a standard normal vector.
// RAS mm in, RAS mm out; deterministic per seed. Radii of kept nodes are kept, spurious
// points get spur_radius_mm.
#pragma once

#include "core/skeleton_graph.h"

#include <cstdint>

namespace brainshift {

struct SkeletonNoiseOptions {
  double perturbation_mm = 0.5;       // >= 0
  double removed_percent = 0;         // in [0, 100)
  double added_percent = 0;           // >= 0, of the nodes left after removal
  int neighbour_levels = 5;           // >= 0
  double spur_min_distance_mm = 2.0;  // > 0
  double spur_max_distance_mm = 5.0;  // >= spur_min_distance_mm
  int spur_min_points = 5;            // >= 1
  int spur_max_points = 25;           // >= spur_min_points
  double spur_step_mm = 1.0;          // > 0, the skeleton's sampling
  double drift = 0.15;                // sd of the direction change per point (unit-free)
  double spur_radius_mm = 0.5;
};

struct SkeletonNoiseReport {
  int input_nodes = 0, removed_nodes = 0, added_nodes = 0, spurious_vessels = 0;
};

// Throws std::invalid_argument on options out of range or a skeleton with fewer than 2
// nodes (or edges indexing outside it).
SkeletonGraph add_skeleton_noise(const SkeletonGraph& skeleton, const SkeletonNoiseOptions& options, std::uint64_t seed,
                                 SkeletonNoiseReport* report = nullptr);

}  // namespace brainshift
