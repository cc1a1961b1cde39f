// imaging/centreline_refinement: a tube between voxel centres is found to a fraction of a
// voxel, on an axis-aligned and an oblique grid; the background does not pull; junctions,
// isolated points and points with no signal stay; bad input refused.
#include "imaging/centreline_refinement.h"

#include <catch2/catch.hpp>

#include <cmath>

using namespace brainshift;

namespace {

// A tube along the grid's k axis through (axis_i, axis_j) in index units, intensity
// background + height * exp(-r^2 / (2 sigma^2)) with r in mm, on voxels of `spacing` mm;
// the grid's axes are rotated by `angle_rad` about k (an oblique volume).
ScalarVolume tube_volume(double axis_i, double axis_j, double spacing, double angle_rad, float background) {
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  const std::array<double, 16> X{c * spacing, -s * spacing, 0, 10, s * spacing, c * spacing, 0, -5,
                                 0,           0,            spacing, 3, 0, 0, 0, 1};
  ScalarVolume v = make_volume<float>({15, 15, 15}, X, background);
  const double sigma_mm = 0.6;
  for (std::int64_t k = 0; k < 15; ++k)
    for (std::int64_t j = 0; j < 15; ++j)
      for (std::int64_t i = 0; i < 15; ++i) {
        const double r2 = spacing * spacing * ((i - axis_i) * (i - axis_i) + (j - axis_j) * (j - axis_j));
        v.at(i, j, k) = background + static_cast<float>(100 * std::exp(-r2 / (2 * sigma_mm * sigma_mm)));
      }
  return v;
}

// The skeleton a voxel tracer gives: voxel centres on the nearest column, k = 3..11.
SkeletonGraph column(const ScalarVolume& v, std::int64_t i, std::int64_t j) {
  SkeletonGraph g;
  for (std::int64_t k = 3; k <= 11; ++k) {
    g.points_ras_mm.push_back(v.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)));
    if (k > 3) g.edges.push_back({static_cast<int>(k - 4), static_cast<int>(k - 3)});
  }
  return g;
}

double distance_to_axis(const ScalarVolume& v, const std::array<double, 3>& p, double axis_i, double axis_j) {
  const auto a = v.ras_of_index(axis_i, axis_j, 0), b = v.ras_of_index(axis_i, axis_j, 1);
  const std::array<double, 3> t{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double tt = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
  const std::array<double, 3> d{p[0] - a[0], p[1] - a[1], p[2] - a[2]};
  const double along = (d[0] * t[0] + d[1] * t[1] + d[2] * t[2]) / tt;
  return std::sqrt(std::max(0.0, d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - along * along));
}

}  // namespace

TEST_CASE("a tube between voxel centres is found to a tenth of a voxel, whatever the grid's orientation",
          "[skeleton][refinement]") {
  const double spacing = GENERATE(0.4, 1.0);
  const double angle = GENERATE(0.0, 0.5);
  const float background = GENERATE(0.f, 40.f);
  CAPTURE(spacing, angle, background);
  const double axis_i = 7.3, axis_j = 6.65;  // 0.3 and -0.35 voxels off the column at (7, 7)
  const ScalarVolume v = tube_volume(axis_i, axis_j, spacing, angle, background);
  SkeletonGraph g = column(v, 7, 7);
  const double before = distance_to_axis(v, g.points_ras_mm[4], axis_i, axis_j);
  REQUIRE(before > 0.4 * spacing);
  CentrelineRefinementReport report;
  refine_centreline(g, v, {}, &report);
  CHECK(report.moved == 9);
  CHECK(report.mean_move_mm == Approx(before).margin(0.1 * spacing));
  for (const auto& p : g.points_ras_mm) CHECK(distance_to_axis(v, p, axis_i, axis_j) < 0.1 * spacing);
  // The points move across the tube only: along it they stay at their voxel centres' k.
  for (std::size_t n = 0; n < g.points_ras_mm.size(); ++n) {
    const auto k = v.ras_of_index(7, 7, 3.0 + static_cast<double>(n));
    CHECK(g.points_ras_mm[n][2] == Approx(k[2]).margin(1e-9));
  }
}

TEST_CASE("junctions, isolated points and points with no signal stay where they are", "[skeleton][refinement]") {
  const ScalarVolume v = tube_volume(7.3, 6.65, 1.0, 0.0, 10.f);
  SkeletonGraph g = column(v, 7, 7);
  // A side branch from the middle point makes it a junction; a lone point far from the
  // tube, in flat background, has no edge.
  const int middle = 4;
  g.points_ras_mm.push_back(v.ras_of_index(9, 7, 7));
  g.edges.push_back({middle, static_cast<int>(g.points_ras_mm.size()) - 1});
  g.points_ras_mm.push_back(v.ras_of_index(1, 1, 7));
  const SkeletonGraph before = g;
  refine_centreline(g, v);
  CHECK(g.points_ras_mm[middle] == before.points_ras_mm[middle]);
  CHECK(g.points_ras_mm.back() == before.points_ras_mm.back());
  CHECK(g.points_ras_mm[0] != before.points_ras_mm[0]);

  // Flat intensity: nothing above the background, nothing moves.
  SkeletonGraph flat = column(v, 7, 7);
  const SkeletonGraph flat_before = flat;
  CentrelineRefinementReport report;
  refine_centreline(flat, make_volume<float>(v.size, v.X_ras_ijk, 5.f), {}, &report);
  CHECK(report.moved == 0);
  CHECK(flat.points_ras_mm == flat_before.points_ras_mm);
}

TEST_CASE("centreline refinement refuses parameters out of range and edges outside the skeleton",
          "[skeleton][refinement]") {
  const ScalarVolume v = tube_volume(7, 7, 1.0, 0.0, 0.f);
  SkeletonGraph g = column(v, 7, 7);
  CHECK_THROWS_WITH(refine_centreline(g, v, {0.0, 1.0}), Catch::Contains("radius_mm = 0") && Catch::Contains("need both > 0"));
  CHECK_THROWS_WITH(refine_centreline(g, v, {1.5, -1.0}), Catch::Contains("slab_mm = -1"));
  g.edges.push_back({0, 99});
  CHECK_THROWS_WITH(refine_centreline(g, v), Catch::Contains("edge [0, 99] outside the 9 points"));
}

TEST_CASE("a configured radius of 0 or less turns the refinement off, a positive one sets its cross-section",
          "[skeleton][refinement]") {
  CHECK_FALSE(centreline_refinement_of_radius(0).has_value());
  CHECK_FALSE(centreline_refinement_of_radius(-1).has_value());
  const auto on = centreline_refinement_of_radius(2.0);
  REQUIRE(on.has_value());
  CHECK(on->radius_mm == 2.0);
  CHECK(on->slab_mm == CentrelineRefinementParameters{}.slab_mm);
}
