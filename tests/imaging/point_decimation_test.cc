// core/point_decimation (§5.2.3): US vessels at 1 point / 2.5 mm and the probe footprint at
// 1 point / 10 mm (Table 4), with the two Poisson-disc properties, topology kept on
// skeletons, determinism and bad input.
#include "core/point_decimation.h"

#include "imaging/vessel_skeleton.h"
#include "imaging/image_grid.h"
#include "tests/imaging/synthetic_vessels.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

using namespace brainshift;
using namespace brainshift::testing;

namespace {

// The reference tree's centrelines sampled every ~0.25 mm, junctions shared.
SkeletonGraph dense_tree_graph(std::vector<double>* branch_lengths_mm) {
  const TubeTree tree = reference_tree();
  SkeletonGraph g;
  auto node = [&](const std::array<double, 3>& p) {
    for (std::size_t q = 0; q < g.points_ras_mm.size(); ++q)
      if (distance_mm(g.points_ras_mm[q], p) < 1e-12) return static_cast<int>(q);
    g.points_ras_mm.push_back(p);
    g.radii_mm.push_back(1.0);
    return static_cast<int>(g.points_ras_mm.size() - 1);
  };
  for (const auto& s : tree.segments) {
    const int a = node(s.a_ras_mm), b = node(s.b_ras_mm);
    const double length = distance_mm(s.a_ras_mm, s.b_ras_mm);
    branch_lengths_mm->push_back(length);
    const int n = static_cast<int>(std::ceil(length / 0.25));
    int previous = a;
    for (int i = 1; i < n; ++i) {
      const double t = static_cast<double>(i) / n;
      g.points_ras_mm.push_back({s.a_ras_mm[0] + t * (s.b_ras_mm[0] - s.a_ras_mm[0]),
                                 s.a_ras_mm[1] + t * (s.b_ras_mm[1] - s.a_ras_mm[1]),
                                 s.a_ras_mm[2] + t * (s.b_ras_mm[2] - s.a_ras_mm[2])});
      g.radii_mm.push_back(1.0 + t);
      const int current = static_cast<int>(g.points_ras_mm.size() - 1);
      g.edges.push_back({previous, current});
      previous = current;
    }
    g.edges.push_back({previous, b});
  }
  return g;
}

}  // namespace

TEST_CASE("footprint at 1 point / 10 mm: kept points >= 10 mm apart, every point within 10 mm", "[decimation]") {
  // A curved 60 x 40 mm patch sampled every 0.5 mm, shuffled with a fixed seed.
  std::vector<std::array<double, 3>> patch;
  for (int a = 0; a <= 120; ++a)
    for (int b = 0; b <= 80; ++b) patch.push_back({0.5 * a, 0.5 * b, 0.002 * (0.5 * a - 30) * (0.5 * a - 30)});
  std::shuffle(patch.begin(), patch.end(), std::mt19937(11));
  const double spacing_mm = 10.0;
  const std::vector<int> kept = decimate_points(patch, spacing_mm);
  REQUIRE(kept.size() > 1);
  CHECK(std::is_sorted(kept.begin(), kept.end()));
  std::vector<std::array<double, 3>> kept_points;
  for (int k : kept) kept_points.push_back(patch[static_cast<std::size_t>(k)]);
  for (std::size_t a = 0; a < kept_points.size(); ++a)
    for (std::size_t b = a + 1; b < kept_points.size(); ++b) CHECK(distance_mm(kept_points[a], kept_points[b]) >= spacing_mm);
  for (const auto& p : patch) REQUIRE(nearest_mm(kept_points, p) < spacing_mm);
  // Counting bounds: discs of radius 10 around the kept points cover the ~2400 mm^2 patch,
  // so there are >= 2400 / (pi 10^2) = 7.6 of them; discs of radius 5 (half the spacing)
  // are disjoint and lie in the patch grown by 5 mm: at most 70 x 50 / (pi 5^2) = 44.
  CHECK(kept.size() >= 8);
  CHECK(kept.size() <= 44);
  CHECK(decimate_points(patch, spacing_mm) == kept);  // deterministic
}

TEST_CASE("vessels at 1 point / 2.5 mm keep junctions, ends and branches", "[decimation]") {
  std::vector<double> lengths;
  const SkeletonGraph dense = dense_tree_graph(&lengths);
  const SkeletonGraph d = decimate_skeleton(dense, 2.5);
  const GraphTopology before = graph_topology(dense), after = graph_topology(d);
  REQUIRE(before.junctions == 2);
  CHECK(after.junctions == before.junctions);
  CHECK(after.ends == before.ends);
  CHECK(after.branches == before.branches);
  CHECK(d.edges.size() == d.points_ras_mm.size() - 1);  // still a tree
  REQUIRE(d.radii_mm.size() == d.points_ras_mm.size());
  // Every input point lies within 2.5 mm of a kept one; edges no longer than 2 x 2.5 mm.
  for (const auto& p : dense.points_ras_mm) REQUIRE(nearest_mm(d.points_ras_mm, p) < 2.5);
  for (const auto& [a, b] : d.edges)
    CHECK(distance_mm(d.points_ras_mm[static_cast<std::size_t>(a)], d.points_ras_mm[static_cast<std::size_t>(b)]) < 5.0);
  // About one point per 2.5 mm of centreline: total length / 2.5, plus the nodes.
  double total_mm = 0;
  for (double l : lengths) total_mm += l;
  CAPTURE(total_mm, d.points_ras_mm.size());
  CHECK(d.points_ras_mm.size() >= 0.7 * total_mm / 2.5);
  CHECK(d.points_ras_mm.size() <= total_mm / 2.5 + 6 + 1);
  // Radii follow their points (each kept radius is one of the input radii at that point).
  for (std::size_t p = 0; p < d.points_ras_mm.size(); ++p) {
    bool found = false;
    for (std::size_t q = 0; q < dense.points_ras_mm.size() && !found; ++q)
      found = dense.points_ras_mm[q] == d.points_ras_mm[p] && dense.radii_mm[q] == d.radii_mm[p];
    CHECK(found);
  }
}

TEST_CASE("a skeleton from skeletonize decimates to the engine's spacing", "[decimation]") {
  const TubeTree tree = reference_tree();
  const std::array<std::int64_t, 3> size{44, 40, 48};
  const auto X = grid_matrix(size, {0.9, 1.0, 0.85}, {0, 0, 0}, {-2, 1, 1}, 23.0);
  const SkeletonResult r = skeletonize(render_mask(tree, size, X));
  const SkeletonGraph d = decimate_skeleton(r.graph, 2.5);
  CHECK(d.points_ras_mm.size() < r.graph.points_ras_mm.size() / 2);
  const GraphTopology t = graph_topology(d);
  CHECK(t.junctions == r.junctions);
  CHECK(t.ends == r.ends);
  CHECK(t.branches == r.branches);
}

TEST_CASE("a closed loop keeps one node and its points", "[decimation]") {
  SkeletonGraph loop;
  const int n = 100;
  for (int i = 0; i < n; ++i) {
    loop.points_ras_mm.push_back({10 * std::cos(2 * M_PI * i / n), 10 * std::sin(2 * M_PI * i / n), 0});
    loop.edges.push_back({i, (i + 1) % n});
  }
  const SkeletonGraph d = decimate_skeleton(loop, 2.5);
  CHECK(d.points_ras_mm.size() >= 20);  // circumference 62.8 mm / 2.5 = 25
  CHECK(d.points_ras_mm.size() <= 26);
  CHECK(d.edges.size() == d.points_ras_mm.size());  // still one closed loop
}

TEST_CASE("decimation refuses bad input with a message naming the value", "[decimation]") {
  REQUIRE_THROWS_WITH(decimate_points({{0, 0, 0}}, 0), Catch::Contains("spacing_mm = 0"));
  REQUIRE_THROWS_WITH(decimate_points({{0, 0, 0}, {0, NAN, 0}}, 1), Catch::Contains("point 1 is not finite"));
  SkeletonGraph g;
  g.points_ras_mm = {{0, 0, 0}, {1, 0, 0}};
  g.edges = {{0, 2}};
  REQUIRE_THROWS_WITH(decimate_skeleton(g, 2.5), Catch::Contains("edge 0 (0, 2) out of range [0, 2)"));
  g.edges = {{0, 1}};
  g.radii_mm = {1.0};
  REQUIRE_THROWS_WITH(decimate_skeleton(g, 2.5), Catch::Contains("1 radii for 2 points"));
  CHECK(decimate_points({}, 1.0).empty());
}
