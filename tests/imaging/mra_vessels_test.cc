// extract_mra_vessels (§5.1.4 + §5.1.5) on a synthetic MRA: a known tree inside a noisy
// head, a bright round blob (a sinus-like distractor), a vessel outside the crop and air
// around the head.
#include "imaging/mra_vessels.h"

#include "imaging/intensity_threshold.h"
#include "imaging/image_grid.h"
#include "tests/imaging/synthetic_vessels.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

using namespace brainshift;
using namespace brainshift::testing;

namespace {

const std::array<double, 3> kTreeCentre{10, 20, 30};
const std::array<double, 3> kBlobCentre{10 - 12, 20 + 12, 30 + 10};  // >= 7 mm from every tube surface
constexpr double kBlobRadiusMm = 4.0;

struct Scene {
  TubeTree tree = reference_tree(kTreeCentre);
  TubeTree outside;
  ScalarVolume mra;
  MraExtractionOptions options;
};

Scene make_scene(const std::array<double, 3>& spacing_mm, double angle_deg) {
  Scene s;
  // A vessel 35 mm to the right of the tree, outside the crop (half extent 24 mm).
  s.outside.segments = {{{kTreeCentre[0] + 35, kTreeCentre[1] - 15, kTreeCentre[2]},
                         {kTreeCentre[0] + 35, kTreeCentre[1] + 15, kTreeCentre[2]}, 1.8, 1.8}};
  std::array<std::int64_t, 3> size{};
  for (int d = 0; d < 3; ++d) size[d] = static_cast<std::int64_t>(std::ceil(96.0 / spacing_mm[d]));
  const auto X = grid_matrix(size, spacing_mm, {kTreeCentre[0] + 8, kTreeCentre[1], kTreeCentre[2]}, {1, -1, 2}, angle_deg);
  const MraScene scene{{kTreeCentre[0], kTreeCentre[1], kTreeCentre[2] - 14}, 34.0, kBlobCentre, kBlobRadiusMm};
  s.mra = render_mra(s.tree, s.outside, scene, size, X, 5u);
  s.options.crop_centre_ras_mm = kTreeCentre;
  s.options.crop_half_extent_mm = {24, 24, 24};
  return s;
}

}  // namespace

TEST_CASE("second-peak threshold: just past the tissue peak of a background + tissue + vessel histogram", "[mra]") {
  std::mt19937 random(1);
  std::normal_distribution<float> background(10, 3), tissue(120, 6), vessel(300, 20);
  std::vector<float> values;
  for (int n = 0; n < 3000; ++n) values.push_back(background(random));
  for (int n = 0; n < 6000; ++n) values.push_back(tissue(random));
  for (int n = 0; n < 600; ++n) values.push_back(vessel(random));
  const HistogramThreshold t = second_peak_threshold(values, "test");
  CHECK(t.peaks_found == 2);
  CHECK(t.peak == Approx(120).margin(4));
  // 5% of a Gaussian peak is 2.45 sd above its centre (+ smoothing and bin width).
  CHECK(t.threshold > 120 + 2 * 6);
  CHECK(t.threshold < 120 + 5 * 6);
  // Without background, the tissue peak is the only one, and it is used.
  values.erase(values.begin(), values.begin() + 3000);
  const HistogramThreshold u = second_peak_threshold(values, "test");
  CHECK(u.peaks_found == 1);
  CHECK(u.threshold == Approx(t.threshold).margin(6));
  REQUIRE_THROWS_WITH(second_peak_threshold(std::vector<float>(10, 3.f), "flat MIP"),
                      Catch::Contains("flat MIP: all 10 values equal 3"));
  REQUIRE_THROWS_WITH(second_peak_threshold({}, "empty MIP"), Catch::Contains("empty MIP: no value"));
}

TEST_CASE("second-peak threshold: many vessel pixels above a Gumbel tissue peak do not lift the threshold", "[mra]") {
  // MIP-like values: air (masked) at 0; tissue rays, each the maximum of 80 voxels of
  // N(60, 8), a Gumbel-shaped peak; and vessel rays spread evenly over [90, 230], 35% of
  // all rays, as in a dense tree's MIP. A Gumbel density falls to 5% of its mode at its
  // 98th percentile (F = exp(-e^-3.977)), so the threshold belongs near the tissue rays'
  // 98th percentile: above their 93rd, and below their 99.7th plus 3 bins (the smoothing
  // of sd 2 bins widens the measured half width, and the ceil adds up to one bin). The
  // vessels hold the smoothed count above 5% of the tissue peak up to 230: the 5% rule
  // alone would put the threshold there, above every vessel.
  std::mt19937 random(3);
  std::normal_distribution<float> voxel(60, 8);
  std::uniform_real_distribution<float> vessel(90, 230);
  std::vector<float> values(1500, 0.0f), tissue;
  for (int n = 0; n < 6000; ++n) {
    float ray = -std::numeric_limits<float>::infinity();
    for (int v = 0; v < 80; ++v) ray = std::max(ray, voxel(random));
    tissue.push_back(ray);
  }
  values.insert(values.end(), tissue.begin(), tissue.end());
  for (int n = 0; n < 4000; ++n) values.push_back(vessel(random));
  std::sort(tissue.begin(), tissue.end());
  const float p93 = tissue[tissue.size() * 93 / 100], p997 = tissue[tissue.size() * 997 / 1000];
  const HistogramThreshold with_vessels = second_peak_threshold(values, "test");
  CAPTURE(with_vessels.threshold, with_vessels.peak, p93, p997);
  const float bin = 230.0f / 256;
  CHECK(with_vessels.peaks_found == 2);
  CHECK(with_vessels.threshold > p93);
  CHECK(with_vessels.threshold < p997 + 3 * bin);
  // Without the vessels, the same bounds (the bins are narrower: [0, max tissue]).
  values.resize(1500 + tissue.size());
  const HistogramThreshold tissue_only = second_peak_threshold(values, "test");
  CHECK(tissue_only.threshold > p93);
  CHECK(tissue_only.threshold < p997 + 3 * bin);
}

TEST_CASE("MRA vessels: the tree is recovered, blob, noise and vessels outside the crop are not", "[mra]") {
  const auto spacing = GENERATE(std::array<double, 3>{0.8, 0.8, 0.8}, std::array<double, 3>{0.9, 1.0, 0.8});
  const double angle = GENERATE(0.0, 20.0);
  CAPTURE(spacing[0], spacing[1], spacing[2], angle);
  const Scene s = make_scene(spacing, angle);
  MraExtractionReport report;
  const SkeletonGraph g = extract_mra_vessels(s.mra, s.options, &report);
  const double voxel = std::max({spacing[0], spacing[1], spacing[2]});
  REQUIRE(!g.points_ras_mm.empty());
  REQUIRE(g.radii_mm.size() == g.points_ras_mm.size());

  int within = 0, on_blob = 0;
  for (const auto& p : g.points_ras_mm) {
    within += centreline_distance_mm(s.tree, p) <= 2 * voxel ? 1 : 0;
    on_blob += distance_mm(p, kBlobCentre) <= kBlobRadiusMm + voxel ? 1 : 0;
    // Inside the crop (plus one voxel for an oblique grid's index-aligned block).
    for (int d = 0; d < 3; ++d) CHECK(std::abs(p[d] - kTreeCentre[d]) <= 24 + 2 * voxel);
  }
  CAPTURE(g.points_ras_mm.size(), within, on_blob, report.threshold, report.mask_voxels, report.junctions);
  CHECK(within >= 0.9 * static_cast<double>(g.points_ras_mm.size()));
  CHECK(on_blob == 0);
  // Bifurcations found where the tree has them.
  CHECK(report.junctions == 2);
  CHECK(report.branches == 5);
  std::vector<int> degree(g.points_ras_mm.size(), 0);
  for (const auto& [a, b] : g.edges) {
    ++degree[static_cast<std::size_t>(a)];
    ++degree[static_cast<std::size_t>(b)];
  }
  std::vector<std::array<double, 3>> junctions;
  for (std::size_t p = 0; p < degree.size(); ++p)
    if (degree[p] >= 3) junctions.push_back(g.points_ras_mm[p]);
  for (const auto& j : s.tree.junctions_ras_mm) CHECK(nearest_mm(junctions, j) <= 2.5);
  // The whole tree is covered: every true centreline sample has a skeleton point nearby
  // (within its radius + 2 voxels; ends are trimmed by about a radius).
  for (const auto& seg : s.tree.segments)
    for (double t = 0.1; t <= 0.9; t += 0.1) {
      std::array<double, 3> q{};
      for (int d = 0; d < 3; ++d) q[d] = seg.a_ras_mm[d] + t * (seg.b_ras_mm[d] - seg.a_ras_mm[d]);
      CHECK(nearest_mm(g.points_ras_mm, q) <= 2 * voxel);
    }
  // The report: a threshold between tissue (100) and vessel (320) intensities.
  CHECK(report.threshold > 110);
  CHECK(report.threshold < 250);
  CHECK(report.components_kept == 1);
  CHECK(report.mask_voxels > 0);
}

TEST_CASE("MRA vessels: deterministic", "[mra]") {
  const Scene s = make_scene({0.9, 1.0, 0.8}, 20.0);
  const SkeletonGraph a = extract_mra_vessels(s.mra, s.options), b = extract_mra_vessels(s.mra, s.options);
  CHECK(a.points_ras_mm == b.points_ras_mm);
  CHECK(a.edges == b.edges);
}

TEST_CASE("MRA vessels: errors for an empty crop, no vessel, bad options", "[mra]") {
  Scene s = make_scene({1.0, 1.0, 1.0}, 0.0);
  MraExtractionOptions far = s.options;
  far.crop_centre_ras_mm = {500, 0, 0};
  REQUIRE_THROWS_WITH(extract_mra_vessels(s.mra, far), Catch::Contains("MRA crop: the box [476, 524]") &&
                                                           Catch::Contains("keeps 0 x"));
  MraExtractionOptions flat_box = s.options;
  flat_box.crop_half_extent_mm[2] = 0;
  REQUIRE_THROWS_WITH(extract_mra_vessels(s.mra, flat_box), Catch::Contains("crop_half_extent_mm[2] = 0"));

  // Noise-only tissue: nothing tubular survives the thresholds and the component filter.
  ScalarVolume noise = make_volume<float>(s.mra.size, s.mra.X_ras_ijk);
  std::mt19937 random(9);
  std::normal_distribution<float> n(100, 10);
  for (auto& x : noise.voxels) x = n(random);
  REQUIRE_THROWS_WITH(extract_mra_vessels(noise, s.options), Catch::StartsWith("no MRA vessel in the crop"));
  ScalarVolume flat = make_volume<float>(s.mra.size, s.mra.X_ras_ijk, 7.f);
  REQUIRE_THROWS_WITH(extract_mra_vessels(flat, s.options), Catch::Contains("all") && Catch::Contains("values equal 7"));
  ScalarVolume bad = s.mra;
  bad.voxels[17] = NAN;
  REQUIRE_THROWS_WITH(extract_mra_vessels(bad, s.options), Catch::Contains("voxel 17 is nan"));
}
