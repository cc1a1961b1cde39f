// extract_doppler_vessels (§5.2.1) on a synthetic Doppler volume: a known tree in a swept
// cone, zero outside it, sparse low-level noise inside it.
#include "imaging/doppler_vessels.h"

#include "imaging/image_grid.h"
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
  CHECK(automatic_doppler_threshold(s.doppler) == report.threshold);  // what the ceilings read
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
  REQUIRE_THROWS_WITH(automatic_doppler_threshold(empty), Catch::Contains("empty (none of its 27000 voxels is > 0)"));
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
  REQUIRE_THROWS_WITH(automatic_doppler_threshold(bad), Catch::Contains("voxel 3 is inf"));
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

TEST_CASE("Doppler vessels: blur and flow dropouts split the tree but keep it on its centreline", "[doppler]") {
  const Scene s = make_scene(25.0);
  ScalarVolume blurred = s.doppler;
  // 3 x 3 x 3 box blur inside the sweep (voxels > 0 stay the only nonzero ones).
  const auto& n = s.doppler.size;
  for (std::int64_t k = 1; k + 1 < n[2]; ++k)
    for (std::int64_t j = 1; j + 1 < n[1]; ++j)
      for (std::int64_t i = 1; i + 1 < n[0]; ++i) {
        if (!(s.doppler.at(i, j, k) > 0)) continue;
        float sum = 0;
        for (int dk = -1; dk <= 1; ++dk)
          for (int dj = -1; dj <= 1; ++dj)
            for (int di = -1; di <= 1; ++di) sum += s.doppler.at(i + di, j + dj, k + dk);
        blurred.at(i, j, k) = std::max(sum / 27.f, 1e-3f);
      }
  // Dropouts: no flow signal in balls of radius 2.5 mm around 3 centreline points.
  const std::array<std::array<double, 3>, 3> gaps{{{-8, -1, -6}, {11, 3.5, 6.5}, {4.5, -7, -2.5}}};
  for (std::int64_t k = 0; k < n[2]; ++k)
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t i = 0; i < n[0]; ++i)
        for (const auto& g : gaps)
          if (blurred.at(i, j, k) > 0 && distance_mm(blurred.ras_of_index(i, j, k), g) < 2.5) blurred.at(i, j, k) = 1e-3f;
  for (const auto& g : gaps) REQUIRE(centreline_distance_mm(s.tree, g) < 0.5);  // the gaps are on the tree

  DopplerExtractionReport report;
  const SkeletonGraph g = extract_doppler_vessels(blurred, {}, &report);
  CAPTURE(report.threshold, report.components_found, report.components_kept, report.branches);
  CHECK(report.components_kept >= 3);  // the dropouts cut the tree
  // The cut ends are hollow (the dropout balls): their medial axis forks to the rim, so
  // fewer points lie within 1 mm of the centreline than without dropouts, but every point
  // stays inside the vessel (the 3-voxel blur widens it by about half a voxel).
  int within = 0;
  for (const auto& p : g.points_ras_mm) {
    within += centreline_distance_mm(s.tree, p) <= 1.0 ? 1 : 0;
    CHECK(tube_signed_distance_mm(s.tree, p) <= 0.25);
  }
  CHECK(within >= 0.7 * static_cast<double>(g.points_ras_mm.size()));
  // Most of the centreline away from the gaps is still found (within 1 mm).
  int samples = 0, found = 0;
  for (const auto& seg : s.tree.segments)
    for (double t = 0.05; t < 1; t += 0.05) {
      std::array<double, 3> q{};
      for (int d = 0; d < 3; ++d) q[d] = seg.a_ras_mm[d] + t * (seg.b_ras_mm[d] - seg.a_ras_mm[d]);
      bool near_gap = false;
      for (const auto& gap : gaps) near_gap = near_gap || distance_mm(q, gap) < 5;
      if (near_gap) continue;
      ++samples;
      double best = 1e9;
      for (const auto& p : g.points_ras_mm) best = std::min(best, distance_mm(p, q));
      found += best <= 1.0 ? 1 : 0;
    }
  CAPTURE(samples, found);
  CHECK(found >= 0.8 * samples);
}
