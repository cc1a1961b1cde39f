#include "core/collision_models.h"

#include <Eigen/Geometry>

#include <stdexcept>
#include <string>

namespace brainshift {
namespace {

template <int K>
void check_indices(const Eigen::Matrix<int, Eigen::Dynamic, K, Eigen::RowMajor>& prims, Eigen::Index count,
                   const char* what) {
  for (Eigen::Index i = 0; i < prims.rows(); ++i) {
    for (int k = 0; k < K; ++k) {
      const int v = prims(i, k);
      if (v < 0 || v >= count) {
        throw std::invalid_argument(std::string(what) + " " + std::to_string(i) + " refers to vertex " +
                                    std::to_string(v) + " outside [0, " + std::to_string(count) + ")");
      }
      for (int j = 0; j < k; ++j) {
        if (prims(i, j) == v) {
          throw std::invalid_argument(std::string(what) + " " + std::to_string(i) + " repeats vertex " +
                                      std::to_string(v));
        }
      }
    }
  }
}

}  // namespace

void SurfaceMesh::validate() const {
  if (!vertices_mm.allFinite()) throw std::invalid_argument("surface mesh has non-finite vertices");
  check_indices<3>(triangles, vertices_mm.rows(), "surface triangle");
}

void VesselSkeleton::validate() const {
  if (!points_mm.allFinite()) throw std::invalid_argument("vessel skeleton has non-finite points");
  check_indices<2>(edges, points_mm.rows(), "vessel edge");
}

VesselSkeleton to_vessel_skeleton(const SkeletonGraph& graph) {
  VesselSkeleton skeleton;
  skeleton.points_mm.resize(static_cast<Eigen::Index>(graph.points_ras_mm.size()), 3);
  for (std::size_t p = 0; p < graph.points_ras_mm.size(); ++p)
    for (int c = 0; c < 3; ++c) skeleton.points_mm(static_cast<Eigen::Index>(p), c) = graph.points_ras_mm[p][c];
  skeleton.edges.resize(static_cast<Eigen::Index>(graph.edges.size()), 2);
  for (std::size_t e = 0; e < graph.edges.size(); ++e)
    for (int c = 0; c < 2; ++c) skeleton.edges(static_cast<Eigen::Index>(e), c) = graph.edges[e][c];
  skeleton.validate();
  return skeleton;
}

Eigen::Vector3d triangle_normal(const Triangles& triangles, int f, const Positions& x) {
  const Eigen::Vector3d a = x.row(triangles(f, 0)).transpose();
  const Eigen::Vector3d b = x.row(triangles(f, 1)).transpose();
  const Eigen::Vector3d c = x.row(triangles(f, 2)).transpose();
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double len = n.norm();
  return len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

}  // namespace brainshift
