#include "core/pn_triangle_surface.h"
#include "core/procedural_mesh.h"

#include <catch2/catch.hpp>

#include <random>

using namespace brainshift;

TEST_CASE("PN patches interpolate the vertices and carry the vertex normals there", "[pn]") {
  const SurfaceMesh sphere = make_ellipsoid_surface(Eigen::Vector3d(30, 20, 25), 2);
  const PnTriangleSurface pn(sphere);
  const Positions normals = vertex_normals(sphere);
  for (int f = 0; f < sphere.triangles.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      Eigen::Vector3d w = Eigen::Vector3d::Zero();
      w[k] = 1;
      const int v = sphere.triangles(f, k);
      CHECK((pn.evaluate(f, w) - sphere.vertices_mm.row(v).transpose()).norm() < 1e-12);
      CHECK((pn.normal(f, w) - normals.row(v).transpose()).norm() < 1e-9);
    }
  }
}

TEST_CASE("projection on the PN surface of a sphere mesh is closer to the sphere than the flat mesh", "[pn]") {
  // On a coarse sphere mesh (~15 mm edges), random points near
  // the sphere are projected on the flat triangles and on the PN patches; the PN
  // points must lie closer to the true sphere of radius 40 mm, with normals closer
  // to the radial direction.
  const double radius = 40;
  const SurfaceMesh mesh = make_ellipsoid_surface(Eigen::Vector3d::Constant(radius), 2);
  const PnTriangleSurface pn(mesh);
  const TriangleSetIndex flat(mesh.vertices_mm, mesh.triangles);
  std::mt19937 rng(2);
  std::normal_distribution<double> g(0, 1);
  double pn_error = 0, flat_error = 0, normal_error = 0;
  int n = 0;
  while (n < 200) {
    Eigen::Vector3d d(g(rng), g(rng), g(rng));
    d.normalize();
    const Eigen::Vector3d q = d * (radius + 3 * g(rng));
    const SurfaceProjection p = pn.project(q);
    pn_error += std::abs(p.point.norm() - radius);
    flat_error += std::abs(flat.closest(q).point.norm() - radius);
    normal_error += (p.outward_normal - p.point.normalized()).norm();
    ++n;
  }
  CAPTURE(pn_error / n, flat_error / n, normal_error / n);
  CHECK(pn_error < 0.5 * flat_error);
  CHECK(normal_error / n < 0.05);
}
