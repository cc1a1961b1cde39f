// A curve skeleton as a graph (vessel centrelines from MRA or Doppler, §5.1.5): points in
// patient RAS mm and undirected edges between them. Plain type, no Eigen and no ITK, so
// that ITK-side extraction and Eigen-side engine code can both use it (DESIGN.md section 3).
// core/collision_models.h converts it to the engine's VesselSkeleton.
#pragma once

#include <array>
#include <vector>

namespace brainshift {

struct SkeletonGraph {
  std::vector<std::array<double, 3>> points_ras_mm;  // #P
  std::vector<std::array<int, 2>> edges;             // #E, indices into points_ras_mm
  std::vector<double> radii_mm;                      // #P, or empty when unknown
};

}  // namespace brainshift
