// A smooth surface over a fixed triangle mesh: curved PN triangles (Vlachos et al.
// 2001), the "Bezier surface computed over the dura mesh" of §6.2.1. Each flat
// triangle with its three vertex normals (area-weighted) becomes a cubic Bezier
// patch that interpolates the vertices, has the vertex normals there and bulges
// outward where the mesh curves, so that dura constraints stay continuous along the
// surface instead of following the mesh facets. The coefficients are computed once,
// since the dura does not move.
//
// project(q) returns the closest point p on the patches (Gauss-Newton on each
// candidate patch's (u, v), clamped to the triangle) and the unit outward normal of
// the patch at p (from its partial derivatives). Coordinates in mm, RAS.
#pragma once

#include "core/collision_models.h"
#include "core/spatial_search.h"

#include <Eigen/Core>

#include <array>
#include <vector>

namespace brainshift {

struct SurfaceProjection {
  Eigen::Vector3d point;           // p, on the surface, mm
  Eigen::Vector3d outward_normal;  // unit
  int triangle = -1;
  double distance_mm = 0;          // |q - p|
};

class PnTriangleSurface {
 public:
  explicit PnTriangleSurface(const SurfaceMesh& mesh);

  // Position on patch f at barycentric weights (w1, w2, w3) of its vertices.
  Eigen::Vector3d evaluate(int f, const Eigen::Vector3d& weights) const;
  // Outward unit normal of patch f at the given weights.
  Eigen::Vector3d normal(int f, const Eigen::Vector3d& weights) const;
  SurfaceProjection project(const Eigen::Vector3d& q_mm) const;
  const SurfaceMesh& mesh() const { return mesh_; }

 private:
  // Control points b300 b030 b003 b210 b120 b201 b021 b102 b012 b111.
  using Patch = std::array<Eigen::Vector3d, 10>;
  void partials(int f, const Eigen::Vector3d& w, Eigen::Vector3d* du, Eigen::Vector3d* dv) const;
  SurfaceProjection project_on_patch(int f, const Eigen::Vector3d& q, const Eigen::Vector3d& start) const;

  SurfaceMesh mesh_;
  std::vector<Patch> patches_;
  std::vector<Eigen::Vector3d> flat_normals_;
  TriangleSetIndex flat_index_;
  double max_bulge_mm_ = 0;  // largest distance of a patch from its flat triangle (bound)
};

// Area-weighted outward vertex normals of a surface mesh (#V x 3, unit rows).
Positions vertex_normals(const SurfaceMesh& mesh);

}  // namespace brainshift
