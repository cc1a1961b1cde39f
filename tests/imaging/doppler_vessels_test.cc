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

// Swept region: a cone of half-angle 40 deg and depth 50 mm pointing from probe_ras (above
// the tree, +S) down. Inside: flow 220 on the vessels (partial volume, noise sd 15) and, on
// 5% of the other voxels, noise uniform in [1, 40]; elsewhere 0.
ScalarVolume synthetic_doppler(const TubeTree& tree, const std::array<std::int64_t, 3>& size,
                               const std::array<double, 16>& X, const std::array<double, 3>& probe_ras, unsigned seed) {
  ScalarVolume v = make_volume<float>(size, X);
  const double voxel = VoxelGrid(v, "test Doppler").min_spacing_mm();
  std::mt19937 random(seed);
  std::uniform_real_distribution<float> uniform(0.f, 1.f);
  std::normal_distribution<float> flow_noise(0.f, 15.f);
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const auto p = v.ras_of_index(i, j, k);
        const double depth = probe_ras[2] - p[2];
        const double off_axis = std::hypot(p[0] - probe_ras[0], p[1] - probe_ras[1]);
        if (depth <= 0 || depth > 50 || off_axis > depth * std::tan(40 * M_PI / 180)) continue;
        const double fraction = std::clamp(0.5 - tube_signed_distance_mm(tree, p) / voxel, 0.0, 1.0);
        float value = 0;
        if (fraction > 0) value = std::max(0.f, static_cast<float>(220 * fraction) + flow_noise(random));
        else if (uniform(random) < 0.05f) value = 1 + 39 * uniform(random);
        v.at(i, j, k) = value;
      }
  return v;
}

struct Scene {
  TubeTree tree = reference_tree({0, 0, 0});
  ScalarVolume doppler;
};

Scene make_scene(double angle_deg) {
  Scene s;
  const std::array<std::int64_t, 3> size{100, 96, 80};
  const auto X = grid_matrix(size, {0.5, 0.5, 0.55}, {0, 0, 0}, {1, 1, 0}, angle_deg);
  s.doppler = synthetic_doppler(s.tree, size, X, {0, 0, 20}, 4u);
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
