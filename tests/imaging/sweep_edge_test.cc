// imaging/sweep_edge: the distance to the swept region's edge and its inward normal, on an
// oblique grid; beyond the grid is outside; an enclosed dark pocket is inside; no edge
// within the search radius; bad input.
#include "imaging/sweep_edge.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

using namespace brainshift;

namespace {

constexpr double kSpacing = 0.5;

// 30 x 20 x 20 voxels of kSpacing mm, the grid's axes turned by 30 degrees about k; the
// sweep (B-mode > 0) is i < sweep_i.
ScalarVolume sweep_volume(std::int64_t sweep_i) {
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  const std::array<double, 16> X{c * kSpacing, -s * kSpacing, 0, 4, s * kSpacing, c * kSpacing, 0, -2,
                                 0,            0,             kSpacing, 7, 0, 0, 0, 1};
  ScalarVolume v = make_volume<float>({30, 20, 20}, X, 0.f);
  for (std::int64_t k = 0; k < 20; ++k)
    for (std::int64_t j = 0; j < 20; ++j)
      for (std::int64_t i = 0; i < sweep_i; ++i) v.at(i, j, k) = 40.f;
  return v;
}

// The RAS direction of the grid's +i, +j axes.
std::array<double, 3> axis_ras(const ScalarVolume& v, int column) {
  return {v.X_ras_ijk[column] / kSpacing, v.X_ras_ijk[4 + column] / kSpacing, v.X_ras_ijk[8 + column] / kSpacing};
}

double dot(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

}  // namespace

TEST_CASE("sweep edge: the distance to a plane edge and its normal into the sweep", "[sweep_edge]") {
  const ScalarVolume v = sweep_volume(20);  // the edge halfway between i = 19 and i = 20
  const std::array<double, 3> into_sweep = axis_ras(v, 0);
  for (double i : {19.0, 17.0, 17.3}) {  // no ties among the nearest outside voxels off the axis
    const auto samples = sweep_edge_near(v, {v.ras_of_index(i, 10, 10)}, 5.0);
    REQUIRE(samples.size() == 1);
    CAPTURE(i);
    CHECK(samples[0].distance_mm == Approx((19.5 - i) * kSpacing).margin(1e-9));
    CHECK(-dot(samples[0].inward_ras, into_sweep) == Approx(1).margin(1e-9));  // -i points into the sweep
  }
  // A point outside the sweep is at the edge.
  CHECK(sweep_edge_near(v, {v.ras_of_index(22, 10, 10)}, 5.0)[0].distance_mm == 0);
}

TEST_CASE("sweep edge: beyond the grid is outside the sweep", "[sweep_edge]") {
  const ScalarVolume v = sweep_volume(30);  // the whole grid is swept
  const auto samples = sweep_edge_near(v, {v.ras_of_index(15, 2, 10)}, 5.0);
  CHECK(samples[0].distance_mm == Approx(2.5 * kSpacing).margin(1e-9));  // the edge at j = -0.5
  CHECK(dot(samples[0].inward_ras, axis_ras(v, 1)) == Approx(1).margin(1e-9));
}

TEST_CASE("sweep edge: a dark pocket the sweep encloses is inside it, one open to the outside is not",
          "[sweep_edge]") {
  ScalarVolume v = sweep_volume(20);
  for (std::int64_t k = 8; k <= 12; ++k)  // a 3 x 5 x 5 pocket of zeros at i = 8..10
    for (std::int64_t j = 8; j <= 12; ++j)
      for (std::int64_t i = 8; i <= 10; ++i) v.at(i, j, k) = 0;
  const std::array<double, 3> beside = v.ras_of_index(12, 10, 10);  // 2 voxels from the pocket
  CHECK(sweep_edge_near(v, {beside}, 5.0)[0].distance_mm == Approx(7.5 * kSpacing).margin(1e-9));  // from i = 19.5
  // Opened to the outside along j (a channel of zeros from the pocket to the face j = 0):
  for (std::int64_t j = 0; j < 8; ++j) v.at(9, j, 10) = 0;
  CHECK(sweep_edge_near(v, {beside}, 5.0)[0].distance_mm == Approx(1.5 * kSpacing).margin(1e-9));  // from i = 10.5
}

TEST_CASE("sweep edge: no edge within the search radius", "[sweep_edge]") {
  const ScalarVolume v = sweep_volume(30);
  const auto samples = sweep_edge_near(v, {v.ras_of_index(15, 10, 10)}, 2.0);  // 5 mm from every face
  CHECK(samples[0].distance_mm == std::numeric_limits<double>::infinity());
  CHECK(dot(samples[0].inward_ras, samples[0].inward_ras) == 0);
  CHECK(sweep_edge_near(v, {}, 2.0).empty());
}

TEST_CASE("sweep edge: bad input is refused with a message", "[sweep_edge]") {
  const ScalarVolume v = sweep_volume(20);
  const std::array<double, 3> p = v.ras_of_index(10, 10, 10);
  CHECK_THROWS_WITH(sweep_edge_near(v, {p}, 0), Catch::Contains("search radius 0 mm"));
  CHECK_THROWS_WITH(sweep_edge_near(v, {p}, 25), Catch::Contains("(0, 20]"));
  CHECK_THROWS_WITH(sweep_edge_near(v, {p, {0, std::nan(""), 0}}, 2), Catch::Contains("point 1 is not finite"));
  ScalarVolume flat = make_volume<float>({30, 20, 1}, v.X_ras_ijk, 1.f);
  CHECK_THROWS_WITH(sweep_edge_near(flat, {p}, 2), Catch::Contains("B-mode volume"));
}
