#include "core/spatial_search.h"
#include "preop/phantom/skeleton_noise.h"
#include "preop/phantom/vascular_tree.h"
#include "test_anatomy.h"

#include <catch2/catch.hpp>

#include <cmath>

namespace brainshift {
namespace {

const SkeletonGraph& tree() {
  static const SkeletonGraph t = [] {
    Anatomy a = test::ellipsoid_anatomy();
    const Tumor tumor = insert_tumor(a, TumorSite::kParietal, {}, 9);
    return grow_vascular_tree(a, tumor, {}, 9);
  }();
  return t;
}

double nearest_mm(const SkeletonGraph& g, const std::array<double, 3>& p) {
  std::vector<Eigen::Vector3d> pts;
  for (const auto& q : g.points_ras_mm) pts.emplace_back(q[0], q[1], q[2]);
  double d2 = 0;
  PointCloudIndex(pts).nearest({p[0], p[1], p[2]}, &d2);
  return std::sqrt(d2);
}

}  // namespace

TEST_CASE("noise model perturbs every node within +-0.5 mm per axis", "[noise]") {
  const SkeletonGraph& t = tree();
  const SkeletonGraph noisy = add_skeleton_noise(t, {}, 1);
  REQUIRE(noisy.points_ras_mm.size() == t.points_ras_mm.size());
  CHECK(noisy.edges == t.edges);
  double max_offset = 0;
  for (std::size_t n = 0; n < t.points_ras_mm.size(); ++n) {
    for (int a = 0; a < 3; ++a) max_offset = std::max(max_offset, std::abs(noisy.points_ras_mm[n][a] - t.points_ras_mm[n][a]));
  }
  CHECK(max_offset <= 0.5);
  CHECK(max_offset > 0.4);  // not vacuous: the offsets use the interval
}

TEST_CASE("noise model removes and adds the percentages asked", "[noise]") {
  const SkeletonGraph& t = tree();
  const int n = static_cast<int>(t.points_ras_mm.size());
  for (double removed : {0.0, 25.0, 50.0, 90.0}) {
    for (double added : {0.0, 20.0, 100.0}) {
      CAPTURE(removed, added);
      SkeletonNoiseOptions o;
      o.removed_percent = removed;
      o.added_percent = added;
      SkeletonNoiseReport r;
      const SkeletonGraph noisy = add_skeleton_noise(t, o, 3, &r);
      const int kept = n - static_cast<int>(std::lround(removed / 100 * n));
      CHECK(r.removed_nodes == n - kept);
      CHECK(r.added_nodes == static_cast<int>(std::lround(added / 100 * kept)));
      CHECK(static_cast<int>(noisy.points_ras_mm.size()) == kept + r.added_nodes);
      CHECK(noisy.radii_mm.size() == noisy.points_ras_mm.size());
      for (const auto& e : noisy.edges) {
        REQUIRE(e[0] < static_cast<int>(noisy.points_ras_mm.size()));
        REQUIRE(e[1] < static_cast<int>(noisy.points_ras_mm.size()));
      }
    }
  }
}

TEST_CASE("noise model removes pieces of branch, not isolated points", "[noise]") {
  // Removing 10% by whole neighbourhoods leaves far fewer kept edges cut than removing
  // isolated points would: count kept nodes that lost a neighbour.
  const SkeletonGraph& t = tree();
  SkeletonNoiseOptions o;
  o.perturbation_mm = 0;
  o.removed_percent = 10;
  const SkeletonGraph noisy = add_skeleton_noise(t, o, 4);
  const auto degree_before = node_degrees(t), degree_after = node_degrees(noisy);
  // Kept nodes keep their order, so match them by position.
  std::size_t k = 0;
  int lost = 0;
  for (std::size_t n = 0; n < t.points_ras_mm.size() && k < noisy.points_ras_mm.size(); ++n) {
    if (t.points_ras_mm[n] != noisy.points_ras_mm[k]) continue;
    lost += degree_after[k] < degree_before[n];
    ++k;
  }
  const int removed = static_cast<int>(t.points_ras_mm.size() - noisy.points_ras_mm.size());
  CAPTURE(lost, removed);
  CHECK(lost < removed / 2);
}

TEST_CASE("spurious vessels start 2-5 mm from the true skeleton", "[noise]") {
  const SkeletonGraph& t = tree();
  SkeletonNoiseOptions o;
  o.perturbation_mm = 0;
  o.added_percent = 30;
  SkeletonNoiseReport r;
  const SkeletonGraph noisy = add_skeleton_noise(t, o, 5, &r);
  REQUIRE(r.spurious_vessels > 0);
  // Spur origins are the added points without a predecessor edge.
  const std::size_t first_added = t.points_ras_mm.size();
  std::vector<bool> has_predecessor(noisy.points_ras_mm.size(), false);
  for (const auto& e : noisy.edges) {
    if (e[1] >= static_cast<int>(first_added)) has_predecessor[e[1]] = true;
  }
  int origins = 0;
  for (std::size_t n = first_added; n < noisy.points_ras_mm.size(); ++n) {
    if (has_predecessor[n]) continue;
    ++origins;
    const double d = nearest_mm(t, noisy.points_ras_mm[n]);
    REQUIRE(d >= 2.0 - 1e-9);
    REQUIRE(d <= 5.0 + 1e-9);
  }
  CHECK(origins == r.spurious_vessels);
}

TEST_CASE("noise model is deterministic per seed and refuses bad percentages", "[noise]") {
  SkeletonNoiseOptions o;
  o.removed_percent = 30;
  o.added_percent = 30;
  const SkeletonGraph a = add_skeleton_noise(tree(), o, 11), b = add_skeleton_noise(tree(), o, 11);
  CHECK(a.points_ras_mm == b.points_ras_mm);
  CHECK(a.edges == b.edges);
  CHECK(add_skeleton_noise(tree(), o, 12).points_ras_mm != a.points_ras_mm);
  o.removed_percent = 100;
  CHECK_THROWS_WITH(add_skeleton_noise(tree(), o, 1), Catch::Contains("removed 100"));
}

}  // namespace brainshift
