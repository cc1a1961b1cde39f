// Decimation of intraoperative point data (Morin et al. 2017 §5.2.3): the US vessel
// skeleton is sampled at 1 point per 2.5 mm and the probe footprint at 1 point per 10 mm
// (Table 4, core/parameters.h), so that the constraint count follows the mesh resolution.
//
// Method: greedy Poisson-disc selection in a fixed order (no randomness, so the same input
// gives the same output): a point is kept iff no point kept before it lies closer than
// spacing_mm. Hence (1) kept points are pairwise >= spacing_mm apart and (2) every input
// point lies within spacing_mm of a kept point. Along a curve visited in order this keeps
// about one point per spacing_mm. Millimetres, any frame (the caller's). Plain interface
// and implementation (a hash grid of cell spacing_mm), usable from ITK-side code.
#pragma once

#include "core/skeleton_graph.h"

#include <array>
#include <vector>

namespace brainshift {

// Indices (increasing) of the kept points of points_mm (#P), visited in index order.
// Throws std::invalid_argument on spacing_mm <= 0 or a non-finite point.
std::vector<int> decimate_points(const std::vector<std::array<double, 3>>& points_mm, double spacing_mm);

// The same selection on a skeleton, keeping its topology: every point of degree != 2
// (ends, junctions, isolated points) is kept first, even closer than spacing_mm to another
// one; then each branch (chain of degree-2 points between two of those) is visited from
// one end to the other, and the kept points of a branch are joined in order. A tree keeps
// its junctions, ends and branch count; a closed loop whose points all fall within
// spacing_mm of its one kept point collapses. Radii (if any) follow their points.
// Property (1) holds for the degree-2 points, (2) for all. Throws std::invalid_argument on
// spacing_mm <= 0, a non-finite point, an edge index out of range or a radii count that is
// neither 0 nor #P.
SkeletonGraph decimate_skeleton(const SkeletonGraph& graph, double spacing_mm);

}  // namespace brainshift
