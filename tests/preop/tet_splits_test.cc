// 1-4 splits (preop/tet_splits.h): a thin boundary node gains two tets, the domain and its
// boundary stay, the new node is interior, and no split makes a tet below the bounds.
#include "preop/tet_splits.h"

#include "../core/test_meshes.h"
#include "tet_mesh_checks.h"
#include "core/mesh_quality.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <set>

using namespace brainshift;
using test::boundary_face_set;
using test::tets_per_node;
using test::total_volume;

namespace {

TetMesh one_tet(const Eigen::Vector3d& apex) {
  TetMesh m;
  m.rest_positions_mm.resize(4, 3);
  m.rest_positions_mm << 0, 0, 0, 10, 0, 0, 5, 8.66, 0, apex.x(), apex.y(), apex.z();
  m.tets.resize(1, 4);
  m.tets << 0, 1, 2, 3;
  m.labels.assign(1, TissueLabel::kTumor);
  m.materials.assign(1, Material{2e-3, 0.4});
  return m;
}

// Boundary nodes in exactly `tets` tets.
int boundary_nodes_in(const TetMesh& m, int tets) {
  const auto count = tets_per_node(m);
  std::set<int> on_boundary;
  for (const auto& f : boundary_face_set(m)) on_boundary.insert(f.begin(), f.end());
  int n = 0;
  for (int v : on_boundary) n += count[v] == tets;
  return n;
}

}  // namespace

TEST_CASE("a 1-4 split puts each corner of a tet in two more tets, keeping the volume and the boundary", "[splits]") {
  TetMesh m = one_tet({5, 2.89, 8.16});  // a regular tet of 10 mm edges
  std::vector<std::uint8_t> subdomains(1, 3);
  const auto faces_before = boundary_face_set(m);
  const double volume = total_volume(m);
  // Its nodes are in 1 tet: ears, which the default leaves to the gate's removal.
  CHECK(split_for_thin_boundary_nodes(m, subdomains, SplitOptions{}).splits == 0);
  SplitOptions ears;
  ears.min_node_tets = 1;
  // No split reaches a radius ratio of 0.99: none at that bound and that fallback; the
  // fallback bound alone lets one through.
  ears.min_radius_ratio = ears.fallback_radius_ratio = 0.99;
  CHECK(split_for_thin_boundary_nodes(m, subdomains, ears).splits == 0);
  ears.fallback_radius_ratio = 0.1;
  const SplitReport r = split_for_thin_boundary_nodes(m, subdomains, ears);
  CHECK(r.splits == 1);  // a split tet is not split again in the same call
  REQUIRE(m.node_count() == 5);
  REQUIRE(m.tet_count() == 4);
  CHECK(tets_per_node(m) == std::vector<int>{3, 3, 3, 3, 4});
  CHECK(boundary_face_set(m) == faces_before);  // the new node 4 is on no boundary face
  CHECK(total_volume(m) == Approx(volume));
  for (int t = 0; t < 4; ++t) {
    CHECK(m.signed_volume(t, m.rest_positions_mm) > 0);
    CHECK(min_dihedral_deg(m, t) >= 10);
  }
  // The attributes of the split tet on all four.
  CHECK(subdomains == std::vector<std::uint8_t>(4, 3));
  CHECK(m.labels == std::vector<TissueLabel>(4, TissueLabel::kTumor));
  for (const Material& material : m.materials) CHECK(material.youngs_modulus_n_per_mm2 == 2e-3);
  m.validate();
  // Called again, a corner now in 3 tets is split again and reaches 5.
  CHECK(split_for_thin_boundary_nodes(m, subdomains, SplitOptions{}).splits >= 1);
  CHECK(tets_per_node(m)[0] >= 5);
  CHECK(total_volume(m) == Approx(volume));
}

TEST_CASE("no split of a sliver, whose four tets would be slivers too", "[splits]") {
  TetMesh m = one_tet({5, 2.89, 0.5});  // flat: dihedral angles near 0 and 180 deg
  std::vector<std::uint8_t> subdomains(1, 1);
  REQUIRE(min_dihedral_deg(m, 0) < 10);
  SplitOptions ears;
  ears.min_node_tets = 1;
  CHECK(split_for_thin_boundary_nodes(m, subdomains, ears).splits == 0);
  CHECK(m.tet_count() == 1);
  CHECK(m.node_count() == 4);
}

// The three tets around the edge (a, b) = ((0, 0, 8), (0, 0, -8)) with the ring x, y, z at
// 10 mm from it: a and b are boundary nodes in 3 tets, the ring's nodes in 2 (ears).
TetMesh edge_fan() {
  TetMesh m;
  m.rest_positions_mm.resize(5, 3);
  m.rest_positions_mm << 0, 0, 8, 0, 0, -8, 10, 0, 0, -5, 8.66, 0, -5, -8.66, 0;
  m.tets.resize(3, 4);
  m.tets << 0, 1, 3, 2, 0, 1, 4, 3, 0, 1, 2, 4;
  m.labels.assign(3, TissueLabel::kBrain);
  m.materials.assign(3, Material{});
  return m;
}

TEST_CASE("around an edge, the splits raise its two nodes in 3 tets and leave the ears, the boundary and the volume",
          "[splits]") {
  TetMesh m = edge_fan();
  for (int t = 0; t < 3; ++t) REQUIRE(m.signed_volume(t, m.rest_positions_mm) > 0);
  std::vector<std::uint8_t> subdomains(3, 1);
  REQUIRE(boundary_nodes_in(m, 3) == 2);
  REQUIRE(boundary_nodes_in(m, 2) == 3);
  const auto faces_before = boundary_face_set(m);
  const double volume = total_volume(m);
  // Each tet holds ring nodes in 2 tets: ears, whose tets are left to the gate.
  CHECK(split_for_thin_boundary_nodes(m, subdomains, SplitOptions{}).splits == 0);
  SplitOptions options;
  options.min_node_tets = 2;  // the ring's nodes count as thin, not as ears, here
  const SplitReport r = split_for_thin_boundary_nodes(m, subdomains, options);
  CAPTURE(r.splits);
  CHECK(r.splits >= 1);
  CHECK(m.node_count() == 5 + r.splits);
  const auto count = tets_per_node(m);
  CHECK(count[0] >= 5);
  CHECK(count[1] >= 5);
  CHECK(boundary_face_set(m) == faces_before);
  CHECK(total_volume(m) == Approx(volume).epsilon(1e-12));
  CHECK(mesh_quality(m).min_dihedral_deg >= 10);
  CHECK(subdomains.size() == static_cast<std::size_t>(m.tet_count()));
  m.validate();
}
