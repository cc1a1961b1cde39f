// skeletonize (§5.1.5) on a known tree of tubes: centreline accuracy, bifurcations, ends,
// topology kept by the B-spline smoothing, radii, bad input, determinism.
#include "imaging/vessel_skeleton.h"

#include "imaging/image_grid.h"
#include "tests/imaging/synthetic_vessels.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

using namespace brainshift;
using namespace brainshift::testing;

namespace {

struct Grid {
  std::array<std::int64_t, 3> size;
  std::array<double, 3> spacing_mm;
  std::array<double, 3> axis;
  double angle_deg;
};

double max_spacing(const Grid& g) { return std::max({g.spacing_mm[0], g.spacing_mm[1], g.spacing_mm[2]}); }

double fraction_within(const SkeletonGraph& graph, const TubeTree& tree, double tolerance_mm) {
  REQUIRE(!graph.points_ras_mm.empty());
  int n = 0;
  for (const auto& p : graph.points_ras_mm) n += centreline_distance_mm(tree, p) <= tolerance_mm ? 1 : 0;
  return static_cast<double>(n) / static_cast<double>(graph.points_ras_mm.size());
}

// Points of degree d (d = 1: ends) or >= 3 (d = 3: junctions).
std::vector<std::array<double, 3>> points_of_degree(const SkeletonGraph& graph, int d) {
  std::vector<int> degree(graph.points_ras_mm.size(), 0);
  for (const auto& [a, b] : graph.edges) {
    ++degree[static_cast<std::size_t>(a)];
    ++degree[static_cast<std::size_t>(b)];
  }
  std::vector<std::array<double, 3>> out;
  for (std::size_t p = 0; p < degree.size(); ++p)
    if (d == 1 ? degree[p] == 1 : degree[p] >= 3) out.push_back(graph.points_ras_mm[p]);
  return out;
}

}  // namespace

TEST_CASE("skeleton of a known tree follows its centreline and finds its bifurcations", "[skeleton]") {
  const Grid g = GENERATE(Grid{{80, 80, 80}, {0.5, 0.5, 0.5}, {0, 0, 1}, 0.0},
                          Grid{{84, 70, 92}, {0.5, 0.6, 0.45}, {1, 2, 3}, 37.0},  // oblique, anisotropic
                          Grid{{44, 40, 48}, {0.9, 1.0, 0.85}, {-2, 1, 1}, 23.0});  // coarse: radius ~2 voxels
  CAPTURE(g.spacing_mm[0], g.spacing_mm[1], g.spacing_mm[2], g.angle_deg);
  const TubeTree tree = reference_tree();
  const auto X = grid_matrix(g.size, g.spacing_mm, {0.5, -0.3, 0.2}, g.axis, g.angle_deg);
  const SkeletonResult r = skeletonize(render_mask(tree, g.size, X));
  const double voxel = max_spacing(g);

  // Accuracy: most points within one voxel of the true centreline. The medial axis of the
  // union of tubes leaves the centrelines near a junction and runs into the round end caps
  // (by up to about a radius), so the few remaining points are only required inside the
  // vessel (up to half a voxel of discretisation).
  CHECK(fraction_within(r.graph, tree, voxel) >= 0.9);
  CHECK(fraction_within(r.graph, tree, 2 * voxel) >= 0.97);
  for (const auto& p : r.graph.points_ras_mm) CHECK(tube_signed_distance_mm(tree, p) <= 0.5 * voxel);
  CHECK(fraction_within(r.voxel_skeleton, tree, 2 * voxel) >= 0.95);

  // Topology: two bifurcations, four ends, five branches, one component.
  CHECK(r.components_found == 1);
  CHECK(r.components_kept == 1);
  CHECK(r.junctions == 2);
  CHECK(r.ends == 4);
  CHECK(r.branches == 5);
  // A junction of tubes of radius r lies where the centrelines meet, within about r.
  const auto junctions = points_of_degree(r.graph, 3);
  for (const auto& j : tree.junctions_ras_mm) CHECK(nearest_mm(junctions, j) <= 2.0);
  // Ends stop at the centre of the end cap (trimmed by about one radius), never beyond.
  const auto ends = points_of_degree(r.graph, 1);
  for (const auto& e : tree.ends_ras_mm) CHECK(nearest_mm(ends, e) <= 2.0 + voxel);

  // Output spacing along branches: about resample_spacing_mm (1 mm), never a long gap.
  double longest_edge = 0;
  for (const auto& [a, b] : r.graph.edges)
    longest_edge = std::max(longest_edge, distance_mm(r.graph.points_ras_mm[static_cast<std::size_t>(a)],
                                                      r.graph.points_ras_mm[static_cast<std::size_t>(b)]));
  CHECK(longest_edge <= 1.6);

  // Radii: on the trunk (true radius 1.8-2 mm) the estimate is within a voxel.
  REQUIRE(r.graph.radii_mm.size() == r.graph.points_ras_mm.size());
  for (std::size_t p = 0; p < r.graph.points_ras_mm.size(); ++p) {
    const auto& q = r.graph.points_ras_mm[p];
    const double t = ((q[0] + 16) * 16 + (q[1] + 2) * 2 + (q[2] + 12) * 12) / (16.0 * 16 + 2 * 2 + 12 * 12);
    if (t > 0.3 && t < 0.7 && centreline_distance_mm(tree, q) < voxel) CHECK(std::abs(r.graph.radii_mm[p] - 1.9) <= voxel);
  }
}

TEST_CASE("B-spline smoothing keeps the voxel tree's ends, junctions and branches", "[skeleton]") {
  const TubeTree tree = reference_tree();
  const std::array<std::int64_t, 3> size{84, 70, 92};
  const auto X = grid_matrix(size, {0.5, 0.6, 0.45}, {0, 0, 0}, {1, 2, 3}, 37.0);
  const auto mask = render_mask(tree, size, X);
  SkeletonParameters p;
  p.smoothing.penalty = GENERATE(0.1, 1.0, 100.0);
  p.resample_spacing_mm = GENERATE(0.5, 2.5);
  CAPTURE(p.smoothing.penalty, p.resample_spacing_mm);
  const SkeletonResult r = skeletonize(mask, p);
  const GraphTopology voxel = graph_topology(r.voxel_skeleton), smooth = graph_topology(r.graph);
  CHECK(smooth.ends == voxel.ends);
  CHECK(smooth.junctions == voxel.junctions);
  CHECK(smooth.branches == voxel.branches);
  CHECK(r.graph.edges.size() == r.graph.points_ras_mm.size() - 1);  // still a tree (one component)
  // End and junction points are the voxel tree's own points.
  for (const auto& e : points_of_degree(r.graph, 1)) CHECK(nearest_mm(points_of_degree(r.voxel_skeleton, 1), e) < 1e-9);
  for (const auto& j : points_of_degree(r.graph, 3)) CHECK(nearest_mm(points_of_degree(r.voxel_skeleton, 3), j) < 1e-9);
}

TEST_CASE("small components are dropped, each large one gives its own skeleton", "[skeleton]") {
  const std::array<std::int64_t, 3> size{60, 40, 40};
  const auto X = grid_matrix(size, {0.5, 0.5, 0.5}, {0, 0, 0}, {0, 0, 1}, 0.0);
  TubeTree two;
  two.segments = {{{-12, -5, 0}, {12, -5, 0}, 1.5, 1.5}, {{-12, 5, 0}, {12, 5, 0}, 1.5, 1.5}};
  auto mask = render_mask(two, size, X);
  mask.at(2, 2, 2) = 1;  // a speck: 0.125 mm^3 < min_component_volume_mm3
  const SkeletonResult r = skeletonize(mask);
  CHECK(r.components_found == 3);
  CHECK(r.components_kept == 2);
  CHECK(r.branches == 2);
  CHECK(r.ends == 4);
  CHECK(r.junctions == 0);
  CHECK(fraction_within(r.graph, two, 0.5) >= 0.9);
}

TEST_CASE("a round blob gives no branch: tips are trimmed to the maximal ball", "[skeleton]") {
  const std::array<std::int64_t, 3> size{40, 40, 40};
  const auto X = grid_matrix(size, {0.5, 0.5, 0.5}, {0, 0, 0}, {0, 0, 1}, 0.0);
  TubeTree blob;
  blob.segments = {{{0, 0, 0}, {0, 0, 0}, 5.0, 5.0}};
  REQUIRE_THROWS_WITH(skeletonize(render_mask(blob, size, X)), Catch::Contains("no skeleton branch found"));
}

TEST_CASE("skeletonize is deterministic", "[skeleton]") {
  const TubeTree tree = reference_tree();
  const std::array<std::int64_t, 3> size{44, 40, 48};
  const auto X = grid_matrix(size, {0.9, 1.0, 0.85}, {0, 0, 0}, {-2, 1, 1}, 23.0);
  const auto volume = render_intensity(tree, size, X, 10.f, 100.f, 5.f, 7u);
  const SkeletonResult a = skeletonize(volume, 55.f), b = skeletonize(volume, 55.f);
  CHECK(a.graph.points_ras_mm == b.graph.points_ras_mm);
  CHECK(a.graph.edges == b.graph.edges);
  CHECK(a.graph.radii_mm == b.graph.radii_mm);
  CHECK(a.junctions >= 2);
}

TEST_CASE("skeletonize refuses bad input with a message naming the value", "[skeleton]") {
  const std::array<std::int64_t, 3> size{20, 20, 20};
  const auto X = grid_matrix(size, {0.5, 0.5, 0.5}, {0, 0, 0}, {0, 0, 1}, 0.0);
  auto mask = make_volume<std::uint8_t>(size, X);
  REQUIRE_THROWS_WITH(skeletonize(mask), Catch::Contains("empty"));
  std::fill(mask.voxels.begin(), mask.voxels.end(), 1);
  REQUIRE_THROWS_WITH(skeletonize(mask), Catch::Contains("every voxel is inside"));
  auto flat = make_volume<std::uint8_t>({20, 20, 1}, X, 1);
  REQUIRE_THROWS_WITH(skeletonize(flat), Catch::Contains("size 1 along axis 2"));
  auto short_buffer = make_volume<std::uint8_t>(size, X, 1);
  short_buffer.voxels.resize(10);
  REQUIRE_THROWS_WITH(skeletonize(short_buffer), Catch::Contains("holds 10 voxels"));
  auto sheared = X;
  sheared[1] = 0.3;
  REQUIRE_THROWS_WITH(skeletonize(make_volume<std::uint8_t>(size, sheared, 1)), Catch::Contains("not orthogonal"));

  mask = render_mask(reference_tree({0, 0, 0}, 0.2), size, X);
  SkeletonParameters p;
  p.resample_spacing_mm = 0;
  REQUIRE_THROWS_WITH(skeletonize(mask, p), Catch::Contains("resample_spacing_mm = 0"));
  p = {};
  p.coverage_scale = 0.5;
  REQUIRE_THROWS_WITH(skeletonize(mask, p), Catch::Contains("coverage_scale = 0.5"));
  p = {};
  p.dbf_exponent = 0;
  REQUIRE_THROWS_WITH(skeletonize(mask, p), Catch::Contains("dbf_exponent = 0"));
  p = {};
  p.smoothing.penalty = -1;
  REQUIRE_THROWS_WITH(skeletonize(mask, p), Catch::Contains("penalty = -1"));
  p = {};
  p.min_component_volume_mm3 = 1e9;
  REQUIRE_THROWS_WITH(skeletonize(mask, p), Catch::Contains("min_component_volume_mm3 = 1e+09"));
}

TEST_CASE("the skeleton does not depend on how much background surrounds the vessels", "[skeleton]") {
  // The same mask with 7 extra background voxels on every side (origin moved so that the
  // voxels keep their RAS positions): skeletonize works on the vessels' block either way.
  const TubeTree tree = reference_tree();
  const std::array<std::int64_t, 3> size{44, 40, 48};
  const auto X = grid_matrix(size, {0.9, 1.0, 0.85}, {0.5, -0.3, 0.2}, {-2, 1, 1}, 23.0);
  const auto mask = render_mask(tree, size, X);
  const std::int64_t pad = 7;
  auto padded_X = X;
  for (int r = 0; r < 3; ++r) padded_X[4 * r + 3] -= pad * (X[4 * r] + X[4 * r + 1] + X[4 * r + 2]);
  auto padded = make_volume<std::uint8_t>({size[0] + 2 * pad, size[1] + 2 * pad, size[2] + 2 * pad}, padded_X);
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i) padded.at(i + pad, j + pad, k + pad) = mask.at(i, j, k);
  const SkeletonResult a = skeletonize(mask), b = skeletonize(padded);
  REQUIRE(a.graph.points_ras_mm.size() == b.graph.points_ras_mm.size());
  CHECK(a.graph.edges == b.graph.edges);
  for (std::size_t p = 0; p < a.graph.points_ras_mm.size(); ++p) CHECK(distance_mm(a.graph.points_ras_mm[p], b.graph.points_ras_mm[p]) < 1e-9);
}
