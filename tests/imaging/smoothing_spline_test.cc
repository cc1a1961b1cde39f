// core/smoothing_spline (§5.1.5 branch smoothing): exact on straight lines, ends kept,
// equal arc-length samples, noise reduced on a known curve, bad input refused.
#include "core/smoothing_spline.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

using namespace brainshift;

namespace {
double dist(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}
}  // namespace

TEST_CASE("a straight polyline stays on its line, with equal spacing and its ends", "[spline]") {
  const double scale = GENERATE(1e-2, 1.0, 1e3);
  CAPTURE(scale);
  std::vector<std::array<double, 3>> line;
  for (int i = 0; i <= 20; ++i) line.push_back({scale * (1 + 0.5 * i), scale * (2 - 0.25 * i), scale * 0.1 * i});
  const double length = dist(line.front(), line.back());
  const ResampledCurve c = smooth_and_resample(line, length / 7, {scale * 2.0, 1.0});
  REQUIRE(c.points_mm.size() == 8);
  CHECK(c.points_mm.front() == line.front());
  CHECK(c.points_mm.back() == line.back());
  for (std::size_t s = 1; s < c.points_mm.size(); ++s) {
    // Collinear: distance to the line through the ends ~ 0 (relative 1e-9 of the length).
    const auto& p = c.points_mm[s];
    const double t = dist(line.front(), p) / length;
    std::array<double, 3> on{};
    for (int d = 0; d < 3; ++d) on[d] = line.front()[d] + t * (line.back()[d] - line.front()[d]);
    CHECK(dist(p, on) <= 1e-9 * length);
    CHECK(dist(c.points_mm[s - 1], p) == Approx(length / 7).epsilon(1e-3));
  }
}

TEST_CASE("smoothing a noisy arc brings it closer to the true arc", "[spline]") {
  // Quarter circle of radius 20 mm sampled every ~0.5 mm, noise sd 0.3 mm.
  std::mt19937 random(3);
  std::normal_distribution<double> noise(0, 0.3);
  std::vector<std::array<double, 3>> noisy;
  const int n = 63;
  for (int i = 0; i <= n; ++i) {
    const double a = 0.5 * M_PI * i / n;
    noisy.push_back({20 * std::cos(a) + (i > 0 && i < n ? noise(random) : 0),
                     20 * std::sin(a) + (i > 0 && i < n ? noise(random) : 0), i > 0 && i < n ? noise(random) : 0});
  }
  auto radial_error = [](const std::array<double, 3>& p) { return std::hypot(std::hypot(p[0], p[1]) - 20, p[2]); };
  double before = 0, after = 0;
  for (const auto& p : noisy) before += radial_error(p) / noisy.size();
  const ResampledCurve c = smooth_and_resample(noisy, 1.0, {2.0, 1.0});
  for (const auto& p : c.points_mm) after += radial_error(p) / c.points_mm.size();
  CAPTURE(before, after);
  CHECK(after < 0.5 * before);
  // Arc length 31.4 mm at 1 mm: 31 pieces.
  CHECK(c.points_mm.size() == 32);
}

TEST_CASE("degenerate and bad polylines", "[spline]") {
  const ResampledCurve same = smooth_and_resample({{1, 2, 3}, {1, 2, 3}}, 1.0, {});
  CHECK(same.points_mm.size() == 2);
  const ResampledCurve two = smooth_and_resample({{0, 0, 0}, {0.2, 0, 0}}, 1.0, {});
  CHECK(two.points_mm.size() == 2);  // shorter than one sample: just its ends
  REQUIRE_THROWS_WITH(smooth_and_resample({{0, 0, 0}}, 1.0, {}), Catch::Contains("1 points (need >= 2)"));
  REQUIRE_THROWS_WITH(smooth_and_resample({{0, 0, 0}, {1, 0, 0}}, -2, {}), Catch::Contains("sampling_mm = -2"));
  REQUIRE_THROWS_WITH(smooth_and_resample({{0, 0, 0}, {1, 0, 0}}, 1, {0, 1}), Catch::Contains("knot_spacing_mm = 0"));
  REQUIRE_THROWS_WITH(smooth_and_resample({{0, 0, 0}, {NAN, 0, 0}}, 1, {}), Catch::Contains("non-finite"));
}
