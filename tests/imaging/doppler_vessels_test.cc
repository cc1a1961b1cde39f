// extract_doppler_vessels (§5.2.1) on a synthetic Doppler volume: a known tree in a swept
// cone, zero outside it, sparse low-level noise inside it.
#include "imaging/doppler_vessels.h"

#include "imaging/voxel_grid.h"
#include "tests/imaging/synthetic_vessels.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <random>

using namespace brainshift;
using namespace brainshift::testing;

namespace {

struct Scene {
  TubeTree tree = reference_tree({0, 0, 0});
  ScalarVolume doppler;
};

Scene make_scene(double angle_deg) {
  Scene s;
  const std::array<std::int64_t, 3> size{100, 96, 80};
  const auto X = grid_matrix(size, {0.5, 0.5, 0.55}, {0, 0, 0}, {1, 1, 0}, angle_deg);
  s.doppler = render_doppler(s.tree, size, X, {0, 0, 20}, 4u);
  return s;
}

}  // namespace

TEST_CASE("Doppler vessels: automatic threshold, the tree's centreline and bifurcations", "[doppler]") {
  const double angle = GENERATE(0.0, 25.0);
  CAPTURE(angle);
  const Scene s = make_scene(angle);
  DopplerExtractionReport report;
  const SkeletonGraph g = extract_doppler_vessels(s.doppler, {}, &report);
  CAPTURE(report.threshold, report.mask_voxels, report.nonzero_voxels, report.junctions, report.components_found);
  CHECK(report.automatic);
  // Otsu between the noise (<= 40) and the flow (~220).
  CHECK(report.threshold > 40);
  CHECK(report.threshold < 180);
  CHECK(report.nonzero_voxels > report.mask_voxels);
  REQUIRE(!g.points_ras_mm.empty());
  int within = 0;
  for (const auto& p : g.points_ras_mm) within += centreline_distance_mm(s.tree, p) <= 0.55 ? 1 : 0;
  CHECK(within >= 0.9 * static_cast<double>(g.points_ras_mm.size()));
  CHECK(report.components_kept == 1);
  CHECK(report.junctions == 2);
  CHECK(report.ends == 4);
  CHECK(report.branches == 5);
  CHECK(g.radii_mm.size() == g.points_ras_mm.size());
}

TEST_CASE("Doppler vessels: an operator threshold overrides the automatic one", "[doppler]") {
  const Scene s = make_scene(0.0);
  DopplerExtractionOptions options;
  options.threshold = 150.f;
  DopplerExtractionReport report, automatic;
  extract_doppler_vessels(s.doppler, options, &report);
  extract_doppler_vessels(s.doppler, {}, &automatic);
  CHECK_FALSE(report.automatic);
  CHECK(report.threshold == 150.f);
  CHECK(report.mask_voxels < automatic.mask_voxels);  // a higher threshold keeps fewer voxels
  CHECK(report.junctions == 2);
}

TEST_CASE("Doppler vessels: deterministic", "[doppler]") {
  const Scene s = make_scene(25.0);
  const SkeletonGraph a = extract_doppler_vessels(s.doppler), b = extract_doppler_vessels(s.doppler);
  CHECK(a.points_ras_mm == b.points_ras_mm);
  CHECK(a.edges == b.edges);
}

TEST_CASE("Doppler vessels: errors for an empty volume, nothing above threshold, bad input", "[doppler]") {
  const std::array<std::int64_t, 3> size{30, 30, 30};
  const auto X = grid_matrix(size, {0.5, 0.5, 0.5}, {0, 0, 0}, {0, 0, 1}, 0.0);
  ScalarVolume empty = make_volume<float>(size, X);
  REQUIRE_THROWS_WITH(extract_doppler_vessels(empty), Catch::Contains("empty (none of its 27000 voxels is > 0)"));
  const Scene s = make_scene(0.0);
  DopplerExtractionOptions high;
  high.threshold = 1e6f;
  REQUIRE_THROWS_WITH(extract_doppler_vessels(s.doppler, high),
                      Catch::Contains("no voxel reaches the threshold (operator threshold 1e+06"));
  // Noise only: small specks, no branch.
  ScalarVolume specks = make_volume<float>(size, X);
  std::mt19937 random(2);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  for (auto& x : specks.voxels) x = u(random) < 0.01f ? 10 + 30 * u(random) : 0.f;
  REQUIRE_THROWS_WITH(extract_doppler_vessels(specks), Catch::Contains("no skeleton branch found") &&
                                                          Catch::Contains("automatic threshold"));
  DopplerExtractionOptions nan_threshold;
  nan_threshold.threshold = NAN;
  REQUIRE_THROWS_WITH(extract_doppler_vessels(s.doppler, nan_threshold), Catch::Contains("Doppler threshold = nan"));
  ScalarVolume bad = s.doppler;
  bad.voxels[3] = INFINITY;
  REQUIRE_THROWS_WITH(extract_doppler_vessels(bad), Catch::Contains("voxel 3 is inf"));
}

TEST_CASE("Doppler vessels: noise on every voxel of the sweep", "[doppler]") {
  const float fraction = GENERATE(0.3f, 1.0f);
  CAPTURE(fraction);
  const TubeTree tree = reference_tree({0, 0, 0});
  const std::array<std::int64_t, 3> size{100, 96, 80};
  const auto X = grid_matrix(size, {0.5, 0.5, 0.55}, {0, 0, 0}, {1, 1, 0}, 25.0);
  const ScalarVolume doppler = render_doppler(tree, size, X, {0, 0, 20}, 4u, fraction);
  DopplerExtractionReport report;
  const SkeletonGraph g = extract_doppler_vessels(doppler, {}, &report);
  CAPTURE(report.threshold, report.mask_voxels, report.nonzero_voxels);
  int within = 0;
  for (const auto& p : g.points_ras_mm) within += centreline_distance_mm(tree, p) <= 0.55 ? 1 : 0;
  CHECK(within >= 0.9 * static_cast<double>(g.points_ras_mm.size()));
  CHECK(report.junctions == 2);
  CHECK(report.threshold > 40);
}
