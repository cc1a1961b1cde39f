// Collision models of the brain (Morin et al. 2017 Fig. 2): the brain-surface
// triangle mesh (also the dura mesh), the vessel skeleton (points + edges) and plain
// point sets (probe footprint, US vessel points). Positions in patient RAS mm.
#pragma once

#include "core/geometry.h"
#include "core/skeleton_graph.h"

#include <Eigen/Core>

namespace brainshift {

using Triangles = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;  // #F x 3
using Edges = Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor>;      // #E x 2

struct SurfaceMesh {
  Positions vertices_mm;  // #V x 3
  Triangles triangles;    // #F x 3, counter-clockwise seen from outside
  void validate() const;  // indices in range, no repeated vertex in a triangle
};

struct VesselSkeleton {
  Positions points_mm;  // #P x 3
  Edges edges;          // #E x 2
  void validate() const;
};

struct PointSet {
  Positions points_mm;  // #P x 3
};

// The engine's form of a skeleton graph (radii dropped). Throws std::invalid_argument on
// an edge index out of range.
VesselSkeleton to_vessel_skeleton(const SkeletonGraph& graph);

// Outward unit normal of triangle f of `surface` at positions x (#V x 3).
Eigen::Vector3d triangle_normal(const Triangles& triangles, int f, const Positions& x);

}  // namespace brainshift
