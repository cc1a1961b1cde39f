// Craniotomy localization (intraop/craniotomy.h) on the engine's procedural scene
// (core/synthetic_scene.h): where the footprint sits against the preop brain surface.
#include "intraop/craniotomy.h"

#include "core/pn_triangle_surface.h"
#include "core/synthetic_scene.h"

#include <catch2/catch.hpp>

using namespace brainshift;

namespace {

const SyntheticScene& scene() {
  static const SyntheticScene s = [] {
    SyntheticSceneOptions o;
    o.fe_spacing_mm = 8;
    o.surface_spacing_mm = 8;
    return make_synthetic_scene(o, MaterialParameters{});
  }();
  return s;
}

// The preop surface vertices within 25 mm of the craniotomy centre, each moved by
// offset_mm along its outward normal.
Positions surface_patch_moved(double offset_mm) {
  const SurfaceMesh& surface = scene().model.surface;
  const Positions normals = vertex_normals(surface);
  std::vector<Eigen::Vector3d> points;
  for (Eigen::Index v = 0; v < surface.vertices_mm.rows(); ++v) {
    const Eigen::Vector3d p = surface.vertices_mm.row(v).transpose();
    if ((p - scene().craniotomy_centre_mm).norm() < 25) points.push_back(p + offset_mm * normals.row(v).transpose());
  }
  Positions out(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t k = 0; k < points.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = points[k].transpose();
  return out;
}

}  // namespace

TEST_CASE("the footprint's elevation is its median signed distance from the preop surface, outside positive",
          "[intraop]") {
  const SurfaceMesh& surface = scene().model.surface;
  for (double offset_mm : {-4.0, 0.0, 3.0}) {
    const Positions footprint = surface_patch_moved(offset_mm);
    REQUIRE(footprint.rows() >= 3);
    const Craniotomy c = locate_craniotomy(footprint, surface, 5);
    CAPTURE(offset_mm, footprint.rows(), c.footprint_elevation_mm, c.footprint_distance_mm);
    // Off a vertex along its normal, the closest point of a convex patch is nearer than
    // the offset by at most the patch's curvature over one edge (radii >= 60 mm, 8 mm edges).
    CHECK(c.footprint_elevation_mm == Approx(offset_mm).margin(0.25));
    CHECK(c.footprint_distance_mm == Approx(std::abs(offset_mm)).margin(0.25));
  }
  // The scene's own footprint is the sagged surface: inside, by about the sag under it.
  const Craniotomy sagged = locate_craniotomy(scene().targets.footprint_mm, surface, 5);
  CAPTURE(sagged.footprint_elevation_mm);
  CHECK(sagged.footprint_elevation_mm < -2);
  CHECK(sagged.footprint_elevation_mm > -6.5);
}
