// The FE mesh quality gate (preop/mesh_gate.h): ears and boundary slivers are found,
// named and removed; a mesh that passes is left as it is.
#include "preop/mesh_gate.h"

#include "../core/test_meshes.h"

#include <catch2/catch.hpp>

using namespace brainshift;

namespace {

// A box of 4 x 4 x 4 cells with one extra tet glued by a face on its top: the apex of the
// extra tet belongs to that tet only (an "ear" CGAL can leave).
TetMesh box_with_ear(double apex_height_mm) {
  TetMesh mesh = test::box(20, 20, 20, 4, 4, 4);
  const Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor> faces = boundary_faces(mesh);
  // A boundary face on the top (z = 20).
  Eigen::Index top = -1;
  for (Eigen::Index f = 0; f < faces.rows() && top < 0; ++f) {
    bool all_top = true;
    for (int c = 0; c < 3; ++c) all_top = all_top && mesh.rest_positions_mm(faces(f, c), 2) > 19.99;
    if (all_top) top = f;
  }
  REQUIRE(top >= 0);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int c = 0; c < 3; ++c) centre += mesh.rest_positions_mm.row(faces(top, c)).transpose() / 3;
  const int apex = mesh.node_count();
  mesh.rest_positions_mm.conservativeResize(apex + 1, 3);
  mesh.rest_positions_mm.row(apex) = (centre + Eigen::Vector3d(0, 0, apex_height_mm)).transpose();
  mesh.tets.conservativeResize(mesh.tet_count() + 1, 4);
  // The outward face (a, b, c) with the apex above it: (a, b, c, apex) is positive.
  mesh.tets.row(mesh.tet_count() - 1) << faces(top, 0), faces(top, 1), faces(top, 2), apex;
  mesh.labels.assign(mesh.tet_count(), TissueLabel::kBrain);
  mesh.materials.assign(mesh.tet_count(), Material{});
  return mesh;
}

}  // namespace

TEST_CASE("mesh gate: a Kuhn box's corner nodes in 1-2 tets are ears, the repair keeps one valid component",
          "[preop][gate]") {
  TetMesh mesh = test::box(20, 20, 20, 4, 4, 4);
  MeshGateOptions options;
  const MeshGateReport before = check_mesh_gate(mesh, options);
  CHECK(before.thin_boundary_nodes > 0);  // e.g. the corner (20, 0, 0) is in 2 tets of its cube
  CHECK(before.min_dihedral_deg >= 45 - 1e-9);  // Kuhn tets: 45, 60 and 90 degrees
  std::vector<std::uint8_t> subdomains(mesh.tet_count(), 1);
  const int tets = mesh.tet_count();
  const MeshGateReport after = repair_mesh_for_gate(mesh, subdomains, options);
  CAPTURE(to_string(after));
  CHECK(after.ear_nodes == 0);  // nodes in 3 tets stay, counted (preop/mesh_gate.h)
  CHECK(after.components == 1);
  CHECK(mesh.tet_count() == tets - after.removed_tets + 3 * after.splits);  // a 1-4 split adds 3
  CHECK(after.removed_tets < tets / 4);
  REQUIRE_NOTHROW(mesh.validate());
}

TEST_CASE("mesh gate: an ear tet is named, then removed with its node", "[preop][gate]") {
  TetMesh mesh = box_with_ear(5.0);
  REQUIRE(mesh.signed_volume(mesh.tet_count() - 1, mesh.rest_positions_mm) > 0);
  MeshGateOptions options;
  options.min_dihedral_deg = 0;  // this test is about node degrees
  const MeshGateReport before = check_mesh_gate(mesh, options);
  CHECK_FALSE(before.passed);
  CHECK(before.thin_boundary_nodes >= 1);
  CHECK_THAT(before.reason, Catch::Contains("fewer than 4 tets"));

  std::vector<std::uint8_t> subdomains(mesh.tet_count(), 1);
  subdomains.back() = 7;  // the ear's subdomain id, which must leave with it
  const Eigen::Vector3d apex = mesh.rest_positions_mm.row(mesh.node_count() - 1).transpose();
  const MeshGateReport after = repair_mesh_for_gate(mesh, subdomains, options);
  CAPTURE(to_string(after));
  CHECK(after.ear_nodes == 0);
  CHECK(after.removed_tets >= 1);
  bool apex_left = false;
  for (int n = 0; n < mesh.node_count(); ++n) apex_left = apex_left || mesh.rest_positions_mm.row(n).transpose() == apex;
  CHECK_FALSE(apex_left);
  CHECK(static_cast<int>(subdomains.size()) == mesh.tet_count());
  CHECK(std::count(subdomains.begin(), subdomains.end(), 7) == 0);
  CHECK(check_mesh_gate(mesh, options).ear_nodes == 0);
  REQUIRE_NOTHROW(mesh.validate());
}

TEST_CASE("mesh gate: a flat sliver on the boundary fails the angle check and is removed", "[preop][gate]") {
  TetMesh mesh = box_with_ear(0.05);  // the glued tet is 0.05 mm high: dihedral angles near 0
  REQUIRE(mesh.signed_volume(mesh.tet_count() - 1, mesh.rest_positions_mm) > 0);
  MeshGateOptions options;
  options.min_boundary_node_tets = 1;  // this test is about angles
  const MeshGateReport before = check_mesh_gate(mesh, options);
  CHECK_FALSE(before.passed);
  CHECK(before.min_dihedral_deg < 10);
  CHECK_THAT(before.reason, Catch::Contains("dihedral"));
  std::vector<std::uint8_t> subdomains(mesh.tet_count(), 1);
  const MeshGateReport after = repair_mesh_for_gate(mesh, subdomains, options);
  CAPTURE(to_string(after));
  CHECK(after.passed);
  CHECK(after.min_dihedral_deg >= 10);
}
