#include "core/procedural_mesh.h"
#include "core/tet_mesh.h"
#include "test_meshes.h"

#include <catch2/catch.hpp>

using namespace brainshift;

TEST_CASE("box mesh is valid, positive and one face-connected component", "[tet_mesh]") {
  const TetMesh mesh = test::box(3, 2, 1, 3, 2, 1);
  REQUIRE(mesh.node_count() == 4 * 3 * 2);
  REQUIRE(mesh.tet_count() == 6 * 6);
  REQUIRE_NOTHROW(mesh.validate());
  double volume = 0;
  for (int t = 0; t < mesh.tet_count(); ++t) volume += mesh.signed_volume(t, mesh.rest_positions_mm);
  CHECK(volume == Approx(6.0).epsilon(1e-12));  // the Kuhn tets tile the box exactly
  CHECK(face_connected_component_count(mesh) == 1);
  // A 3 x 2 x 1 box has 2 (3*2 + 3*1 + 2*1) = 22 unit squares, 2 triangles each.
  CHECK(boundary_faces(mesh).rows() == 44);
}

TEST_CASE("boundary faces are oriented outward", "[tet_mesh]") {
  const TetMesh mesh = test::box(2, 2, 2, 2, 2, 2);
  const auto faces = boundary_faces(mesh);
  const Eigen::Vector3d centre(1, 1, 1);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d a = mesh.rest_positions_mm.row(faces(f, 0)).transpose();
    const Eigen::Vector3d b = mesh.rest_positions_mm.row(faces(f, 1)).transpose();
    const Eigen::Vector3d c = mesh.rest_positions_mm.row(faces(f, 2)).transpose();
    CHECK((b - a).cross(c - a).dot((a + b + c) / 3 - centre) > 0);
  }
}

TEST_CASE("hemi-ellipsoid mesh is valid and connected after snapping", "[tet_mesh]") {
  const TetMesh mesh = make_hemi_ellipsoid_mesh(Eigen::Vector3d(70, 85, 60), 12.0);
  REQUIRE_NOTHROW(mesh.validate());
  CHECK(face_connected_component_count(mesh) == 1);
  // Snapped boundary nodes lie near the ellipsoid: a staircase of 12 mm cells would be
  // off by about a quarter cell (3 mm) on average; snapping must do better.
  const SurfaceMesh s = boundary_surface(mesh);
  double deviation = 0;
  int lateral = 0;
  for (Eigen::Index v = 0; v < s.vertices_mm.rows(); ++v) {
    const Eigen::Vector3d p = s.vertices_mm.row(v).transpose();
    if (p.x() <= 0) continue;  // the midline face stays flat
    ++lateral;
    deviation += std::abs(p.cwiseQuotient(Eigen::Vector3d(70, 85, 60)).norm() - 1) * 60;
  }
  CAPTURE(deviation / lateral);
  CHECK(deviation / lateral < 0.2 * 12.0);
}

TEST_CASE("bad meshes are refused with a message naming the problem", "[tet_mesh]") {
  TetMesh mesh = test::box(1, 1, 1, 1, 1, 1);
  SECTION("empty") {
    TetMesh empty;
    CHECK_THROWS_WITH(empty.validate(), Catch::Contains("empty"));
  }
  SECTION("inverted") {
    std::swap(mesh.tets(2, 0), mesh.tets(2, 1));
    CHECK_THROWS_WITH(mesh.validate(), Catch::Contains("tet 2 is inverted"));
  }
  SECTION("degenerate") {
    mesh.rest_positions_mm.row(mesh.tets(0, 3)) = mesh.rest_positions_mm.row(mesh.tets(0, 0)) * 0.5 +
                                                  mesh.rest_positions_mm.row(mesh.tets(0, 1)) * 0.5;
    CHECK_THROWS_WITH(mesh.validate(), Catch::Contains("degenerate"));
  }
  SECTION("node index out of range") {
    mesh.tets(1, 2) = 99;
    CHECK_THROWS_WITH(mesh.validate(), Catch::Contains("tet 1 refers to node 99"));
  }
  SECTION("Poisson ratio 0.5") {
    mesh.materials[0].poisson_ratio = 0.5;
    CHECK_THROWS_WITH(mesh.validate(), Catch::Contains("Poisson ratio nu = 0.5"));
  }
  SECTION("non-positive Young's modulus") {
    mesh.materials[3].youngs_modulus_n_per_mm2 = 0;
    CHECK_THROWS_WITH(mesh.validate(), Catch::Contains("tet 3") && Catch::Contains("Young's modulus"));
  }
}
