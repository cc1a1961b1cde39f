// Procedural tetrahedral meshes for the engine's tests and benchmark: a box and a
// hemi-ellipsoid ("hemisphere brain"), cut into conforming Kuhn tetrahedra (six per
// grid cell, all sharing the cell's main diagonal), positively oriented. Sizes in mm.
// Not a substitute for the patient meshes of preop/ (CGAL Mesh_3): their surfaces
// are staircases of the grid.
#pragma once

#include "core/collision_models.h"
#include "core/tet_mesh.h"

#include <Eigen/Core>

namespace brainshift {

// nx x ny x nz cells spanning [origin, origin + size] (mm); all tets labelled brain.
TetMesh make_box_mesh(const Eigen::Vector3d& origin_mm, const Eigen::Vector3d& size_mm, int nx, int ny, int nz);

// Cells of edge spacing_mm whose centre lies in the half ellipsoid
// {x >= 0, (x/rx)^2 + (y/ry)^2 + (z/rz)^2 <= 1} (x is the medial-lateral axis, x = 0
// the midline), the boundary nodes then moved onto the ellipsoid where that keeps
// every tet above 5% of its volume; unused grid nodes dropped. Throws std::invalid_argument on a non-positive spacing or radius.
TetMesh make_hemi_ellipsoid_mesh(const Eigen::Vector3d& radii_mm, double spacing_mm);

// A smooth closed triangulation of an ellipsoid centred at the origin: an icosphere
// subdivided `subdivision_level` times (10 * 4^level + 2 vertices) scaled by the
// radii. Outward-oriented. Throws on a level outside [1, 6].
SurfaceMesh make_ellipsoid_surface(const Eigen::Vector3d& radii_mm, int subdivision_level);
// The same with its x < 0 half flattened onto the midline disc x = 0.
SurfaceMesh make_hemi_ellipsoid_surface(const Eigen::Vector3d& radii_mm, int subdivision_level);

// The boundary surface of a tet mesh as a collision mesh (its own compact vertex list).
SurfaceMesh boundary_surface(const TetMesh& mesh);

}  // namespace brainshift
