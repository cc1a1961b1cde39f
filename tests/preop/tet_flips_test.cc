// 2-3 and 3-2 flips (preop/tet_flips.h): a thin boundary node gains tets, the domain and
// its boundary stay, invalid and mixed-material flips are not made, and on a jittered box
// the flips never lower the smallest dihedral angle.
#include "preop/tet_flips.h"

#include "../core/test_meshes.h"
#include "tet_mesh_checks.h"
#include "core/mesh_quality.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <random>
#include <set>

using namespace brainshift;
using test::total_volume;

namespace {

// Two tets on the triangle x, y, z (z = 0) with apexes v above and q below.
TetMesh bipyramid(double q_offset_x) {
  TetMesh m;
  m.rest_positions_mm.resize(5, 3);
  m.rest_positions_mm << 1, 0, 0, -0.5, 0.866, 0, -0.5, -0.866, 0, 0, 0, 1, q_offset_x, 0, -1;
  m.tets.resize(2, 4);
  m.tets << 0, 1, 2, 3, 0, 2, 1, 4;  // both positive
  m.labels.assign(2, TissueLabel::kBrain);
  m.materials.assign(2, Material{});
  return m;
}

}  // namespace

TEST_CASE("a 2-3 flip gives a boundary node in one tet three, keeping the volume and the boundary", "[flips]") {
  TetMesh m = bipyramid(0);
  std::vector<std::uint8_t> subdomains(2, 1);
  const auto faces_before = test::boundary_face_set(m);
  const double volume = total_volume(m);
  const FlipReport r = improve_by_flips(m, subdomains, FlipOptions{});
  CHECK(r.flips_23 == 1);
  REQUIRE(m.tet_count() == 3);
  CHECK(subdomains.size() == 3);
  CHECK(m.labels.size() == 3);
  CHECK(test::tets_per_node(m)[3] == 3);  // the apex v
  CHECK(test::tets_per_node(m)[4] == 3);  // and q
  CHECK(total_volume(m) == Approx(volume));
  for (int t = 0; t < 3; ++t) CHECK(m.signed_volume(t, m.rest_positions_mm) > 0);
  CHECK(test::boundary_face_set(m) == faces_before);
  m.validate();
}

TEST_CASE("no flip when the edge between the apexes misses the face, or the tets differ in material", "[flips]") {
  SECTION("the segment v-q passes outside the triangle") {
    TetMesh m = bipyramid(3.0);
    std::vector<std::uint8_t> subdomains(2, 1);
    CHECK(improve_by_flips(m, subdomains, FlipOptions{}).flips_23 == 0);
    CHECK(m.tet_count() == 2);
  }
  SECTION("a brain and a tumor tet") {
    TetMesh m = bipyramid(0);
    m.labels[1] = TissueLabel::kTumor;
    std::vector<std::uint8_t> subdomains = {1, 2};
    CHECK(improve_by_flips(m, subdomains, FlipOptions{}).flips_23 == 0);
    CHECK(m.tet_count() == 2);
  }
}

TEST_CASE("on a jittered box the flips never lower the smallest angle nor change the domain", "[flips]") {
  TetMesh m = test::box(20, 20, 20, 5, 5, 5);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> jitter(-1.2, 1.2);
  for (int n = 0; n < m.node_count(); ++n)
    for (int d = 0; d < 3; ++d) {
      const double x = m.rest_positions_mm(n, d);
      if (x > 1e-9 && x < 20 - 1e-9) m.rest_positions_mm(n, d) += jitter(rng);  // interior coordinates only
    }
  m.labels.assign(m.tet_count(), TissueLabel::kBrain);
  m.materials.assign(m.tet_count(), Material{});
  std::vector<std::uint8_t> subdomains(m.tet_count(), 1);
  const MeshQuality before = mesh_quality(m);
  const auto faces_before = test::boundary_face_set(m);
  const double volume = total_volume(m);
  FlipOptions options;
  options.min_dihedral_deg = 25;  // the jitter leaves several tets below this
  const FlipReport r = improve_by_flips(m, subdomains, options);
  CAPTURE(before.min_dihedral_deg, r.flips_23, r.flips_32);
  CHECK(r.flips_23 + r.flips_32 > 0);
  const MeshQuality after = mesh_quality(m);
  CHECK(after.min_dihedral_deg >= before.min_dihedral_deg - 1e-9);
  CHECK(total_volume(m) == Approx(volume).epsilon(1e-12));
  CHECK(test::boundary_face_set(m) == faces_before);
  CHECK(subdomains.size() == static_cast<std::size_t>(m.tet_count()));
  for (int t = 0; t < m.tet_count(); ++t) REQUIRE(m.signed_volume(t, m.rest_positions_mm) > 0);
  m.validate();
}
