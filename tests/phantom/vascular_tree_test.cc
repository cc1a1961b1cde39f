#include "preop/phantom/label_numbers.h"
#include "preop/phantom/vascular_tree.h"
#include "test_anatomy.h"

#include <catch2/catch.hpp>

#include <cmath>

namespace brainshift {
namespace L = phantom_labels;

namespace {
struct Grown {
  Anatomy anatomy;
  Tumor tumor;
  SkeletonGraph tree;
};
const Grown& grown() {
  static const Grown g = [] {
    Grown out{test::ellipsoid_anatomy(), {}, {}};
    out.tumor = insert_tumor(out.anatomy, TumorSite::kFrontal, {}, 5);
    out.tree = grow_vascular_tree(out.anatomy, out.tumor, {}, 5);
    return out;
  }();
  return g;
}
}  // namespace

TEST_CASE("vascular tree nodes lie in the cerebrum of the tumor's hemisphere", "[tree]") {
  const auto& g = grown();
  REQUIRE(g.tree.points_ras_mm.size() > 200);
  for (const auto& p : g.tree.points_ras_mm) {
    REQUIRE(label_at(g.anatomy.labels, p) == L::kBrain);
    REQUIRE(p[0] > g.anatomy.midline_x_mm);
  }
}

TEST_CASE("vascular tree is a forest with bifurcations and Murray radii in range", "[tree]") {
  const auto& g = grown();
  const auto& t = g.tree;
  REQUIRE(t.radii_mm.size() == t.points_ras_mm.size());
  CHECK(t.edges.size() < t.points_ras_mm.size());  // a forest: fewer edges than nodes
  const auto degree = node_degrees(t);
  int bifurcations = 0;
  for (int d : degree) bifurcations += d >= 3;
  CHECK(bifurcations >= 10);
  double r_max = 0;
  for (double r : t.radii_mm) {
    REQUIRE(r >= 0.5 - 1e-12);
    REQUIRE(r <= 2.0 + 1e-12);
    r_max = std::max(r_max, r);
  }
  CHECK(r_max > 1.0);
  // Edges are one step long and a parent is never thinner than its child.
  for (const auto& e : t.edges) {
    double d2 = 0;
    for (int k = 0; k < 3; ++k) d2 += std::pow(t.points_ras_mm[e[0]][k] - t.points_ras_mm[e[1]][k], 2);
    REQUIRE(std::sqrt(d2) == Approx(1.0).epsilon(1e-9));
    REQUIRE(t.radii_mm[e[0]] >= t.radii_mm[e[1]] - 1e-12);
  }
}

TEST_CASE("vascular tree growth is deterministic per seed", "[tree]") {
  const auto& g = grown();
  const SkeletonGraph again = grow_vascular_tree(g.anatomy, g.tumor, {}, 5);
  CHECK(again.points_ras_mm == g.tree.points_ras_mm);
  CHECK(again.edges == g.tree.edges);
  const SkeletonGraph other = grow_vascular_tree(g.anatomy, g.tumor, {}, 6);
  CHECK(other.points_ras_mm != g.tree.points_ras_mm);
}

}  // namespace brainshift
