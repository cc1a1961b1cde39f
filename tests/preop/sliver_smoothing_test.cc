// Interior node moves for slivers (preop/sliver_smoothing.h): a node pushed into a flat
// tet moves back out, boundary nodes and interface nodes stay, the volume stays.
#include "preop/sliver_smoothing.h"

#include "../core/test_meshes.h"
#include "tet_mesh_checks.h"
#include "core/mesh_quality.h"

#include <catch2/catch.hpp>

using namespace brainshift;
using test::total_volume;

namespace {

// A 3 x 3 x 3 Kuhn box of 30 mm whose interior node nearest (10, 10, 10) is moved most of
// the way onto the plane of one of its tets' opposite faces: that tet becomes a sliver.
struct Slivered {
  TetMesh mesh;
  int node = -1;
};

Slivered slivered_box() {
  Slivered s{test::box(30, 30, 30, 3, 3, 3)};
  TetMesh& m = s.mesh;
  for (int n = 0; n < m.node_count(); ++n)
    if ((m.rest_positions_mm.row(n) - Eigen::RowVector3d(10, 10, 10)).norm() < 1e-9) s.node = n;
  REQUIRE(s.node >= 0);
  for (int t = 0; t < m.tet_count(); ++t) {
    int c = 0;
    while (c < 4 && m.tets(t, c) != s.node) ++c;
    if (c == 4) continue;
    std::array<Eigen::Vector3d, 3> f;
    int k = 0;
    for (int d = 0; d < 4; ++d)
      if (d != c) f[k++] = m.rest_positions_mm.row(m.tets(t, d)).transpose();
    const Eigen::Vector3d n = (f[1] - f[0]).cross(f[2] - f[0]).normalized();
    const Eigen::Vector3d x = m.rest_positions_mm.row(s.node).transpose();
    m.rest_positions_mm.row(s.node) = (x - 0.8 * n.dot(x - f[0]) * n).transpose();  // 80% of the way to the face
    break;
  }
  m.labels.assign(m.tet_count(), TissueLabel::kBrain);
  m.materials.assign(m.tet_count(), Material{});
  return s;
}

}  // namespace

TEST_CASE("a sliver's free interior node moves until the sliver opens, and nothing else moves", "[smoothing]") {
  Slivered s = slivered_box();
  TetMesh& m = s.mesh;
  for (int t = 0; t < m.tet_count(); ++t) REQUIRE(m.signed_volume(t, m.rest_positions_mm) > 0);
  const double before = mesh_quality(m).min_dihedral_deg;
  REQUIRE(before < 10);
  const auto rest = m.rest_positions_mm;
  const double volume = total_volume(m);
  const std::vector<std::uint8_t> subdomains(m.tet_count(), 1);
  const SliverSmoothingReport r = smooth_interior_slivers(m, subdomains, SliverSmoothingOptions{});
  CAPTURE(before, r.moves, r.passes);
  CHECK(r.moves >= 1);
  CHECK(mesh_quality(m).min_dihedral_deg >= 10);
  for (int t = 0; t < m.tet_count(); ++t) CHECK(m.signed_volume(t, m.rest_positions_mm) > 0);
  CHECK(total_volume(m) == Approx(volume).epsilon(1e-12));  // only an interior node moved
  for (int n = 0; n < m.node_count(); ++n)
    if (n != s.node) CHECK(m.rest_positions_mm.row(n) == rest.row(n));
  m.validate();
}

TEST_CASE("a node on a subdomain interface is not moved, nor is a mesh without slivers", "[smoothing]") {
  Slivered s = slivered_box();
  TetMesh& m = s.mesh;
  std::vector<std::uint8_t> subdomains(m.tet_count(), 1);
  for (int t = 0; t < m.tet_count(); ++t)
    for (int c = 0; c < 4; ++c)
      if (m.tets(t, c) == s.node && c == 0) subdomains[t] = 2;  // some of its tets in another subdomain
  const auto rest = m.rest_positions_mm;
  CHECK(smooth_interior_slivers(m, subdomains, SliverSmoothingOptions{}).moves == 0);
  CHECK(m.rest_positions_mm == rest);

  TetMesh box = test::box(30, 30, 30, 3, 3, 3);  // Kuhn tets: 45 deg and up
  const auto box_rest = box.rest_positions_mm;
  CHECK(smooth_interior_slivers(box, std::vector<std::uint8_t>(box.tet_count(), 1), SliverSmoothingOptions{}).moves == 0);
  CHECK(box.rest_positions_mm == box_rest);
}
