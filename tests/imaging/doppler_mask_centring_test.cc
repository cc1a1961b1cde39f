// imaging/doppler_mask_centring: a point not cut moves to the middle of its vessel's
// Doppler mask; a point of a vessel the sweep's edge cuts moves along the edge to the middle
// of its mask, across the vessel's own axis (grid-aligned and tilted), and not across the
// edge; a vessel leaving through the edge, a point with no mask and a radius of 0 leave the
// point where it is; bad input.
#include "imaging/doppler_mask_centring.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

using namespace brainshift;

namespace {

constexpr double kSpacing = 0.4;
constexpr double kEdgeY = 6.2;  // the sweep: y < kEdgeY (RAS = index * kSpacing)

// A Doppler mask (100 inside, 0 elsewhere) of a vessel of radius 1.5 mm along the unit
// direction (c, 0, s) through (8, 6, 6), seen only where y < edge_y: at kEdgeY its axis lies
// 0.2 mm inside the sweep's edge, and 1.7 mm of its 3 mm are seen across it.
ScalarVolume cut_vessel(double tilt_rad, double edge_y = kEdgeY) {
  const std::array<double, 16> X{kSpacing, 0, 0, 0, 0, kSpacing, 0, 0, 0, 0, kSpacing, 0, 0, 0, 0, 1};
  ScalarVolume v = make_volume<float>({40, 30, 30}, X, 0.f);
  const double c = std::cos(tilt_rad), s = std::sin(tilt_rad);
  for (std::int64_t k = 0; k < 30; ++k)
    for (std::int64_t j = 0; j < 30; ++j)
      for (std::int64_t i = 0; i < 40; ++i) {
        const double x = i * kSpacing - 8, y = j * kSpacing - 6, z = k * kSpacing - 6;
        const double along = c * x + s * z;
        const double r2 = x * x + y * y + z * z - along * along;
        if (r2 <= 1.5 * 1.5 && j * kSpacing < edge_y) v.at(i, j, k) = 100.f;
      }
  return v;
}

SweepEdgeSample cut_by(const std::array<double, 3>& inward) {
  SweepEdgeSample e;
  e.distance_mm = 0.5;
  e.inward_ras = inward;
  return e;
}

}  // namespace

TEST_CASE("A cut vessel's point moves along the edge to the middle of its mask", "[centring]") {
  for (const double tilt_deg : {0.0, 20.0}) {
    CAPTURE(tilt_deg);
    const double tilt = tilt_deg * M_PI / 180;
    const ScalarVolume doppler = cut_vessel(tilt);
    // b = t x n with n = -y (into the sweep): (sin, 0, -cos). The point lies 0.8 mm off the
    // axis along b and 0.7 mm into the sweep across it.
    const std::array<double, 3> b{std::sin(tilt), 0, -std::cos(tilt)};
    const std::array<double, 3> p{8 - 0.8 * b[0], 5.3, 6 - 0.8 * b[2]};
    DopplerMaskCentringReport report;
    const auto centred = centre_on_doppler_mask(doppler, 50, {p}, {cut_by({0, -1, 0})}, {}, &report);
    REQUIRE(centred.size() == 1);
    const auto& q = centred[0];
    CAPTURE(q[0], q[1], q[2]);
    CHECK(report.cut == 1);
    CHECK(report.cut_moved == 1);
    CHECK(q[1] == Approx(p[1]).margin(1e-12));  // not across the edge
    // Along b, the offset from the axis is gone; the move is along b only.
    const double off_axis = (q[0] - 8) * b[0] + (q[2] - 6) * b[2];
    CHECK(std::abs(off_axis) < 0.1);
    const double along_axis_move = (q[0] - p[0]) * std::cos(tilt) + (q[2] - p[2]) * std::sin(tilt);
    CHECK(std::abs(along_axis_move) < 0.1);
    CHECK(report.cut_mean_move_mm == Approx(0.8).margin(0.1));
  }
}

TEST_CASE("A point not cut moves to the middle of its mask across the vessel", "[centring]") {
  const ScalarVolume doppler = cut_vessel(20 * M_PI / 180, 1e9);  // the whole vessel seen
  const double c = std::cos(20 * M_PI / 180), s = std::sin(20 * M_PI / 180);
  // 0.7 mm off the axis along y, 0.6 mm along (-s, 0, c), 1 mm along it from (8, 6, 6).
  const std::array<double, 3> p{8 + c - 0.6 * s, 6 - 0.7, 6 + s + 0.6 * c};
  const auto off_axis = [&](const std::array<double, 3>& q) {
    return std::hypot(q[1] - 6, -(q[0] - 8) * s + (q[2] - 6) * c);
  };
  const auto along_axis = [&](const std::array<double, 3>& q) { return (q[0] - 8) * c + (q[2] - 6) * s; };
  // A cross-section wider than the vessel's 1.5 mm and the offset together: to the middle.
  DopplerMaskCentringParameters wide;
  wide.whole_radius_mm = 3;
  DopplerMaskCentringReport report;
  const auto q = centre_on_doppler_mask(doppler, 50, {p}, {cut_by({0, 0, 0})}, wide, &report)[0];
  CAPTURE(q[0], q[1], q[2]);
  CHECK(report.whole == 1);
  CHECK(report.whole_moved == 1);
  CHECK(off_axis(q) < 0.1);
  CHECK(along_axis(q) == Approx(1.0).margin(0.1));  // not along the vessel
  CHECK(report.whole_mean_move_mm == Approx(std::hypot(0.7, 0.6)).margin(0.1));
  // The default 1.5 mm sees part of the cross-section: a step towards the middle.
  const auto step = centre_on_doppler_mask(doppler, 50, {p}, {cut_by({0, 0, 0})})[0];
  CHECK(off_axis(step) < 0.6 * off_axis(p));
  CHECK(along_axis(step) == Approx(1.0).margin(0.1));
}

TEST_CASE("A vessel leaving through the edge, no mask and a radius of 0 leave the point", "[centring]") {
  const ScalarVolume doppler = cut_vessel(0);
  const std::array<double, 3> p{8, 5.3, 6.8};
  const std::array<double, 3> far{8, 1.0, 1.0};  // no mask voxel within 2 mm
  DopplerMaskCentringReport report;
  const auto centred =
      centre_on_doppler_mask(doppler, 50, {p, far, far}, {cut_by({1, 0, 0}), cut_by({0, -1, 0}), cut_by({0, 0, 0})},
                             {}, &report);
  CHECK(report.cut == 2);  // the normal along the vessel (x) and the far point
  CHECK(report.whole == 1);
  CHECK(report.cut_moved + report.whole_moved == 0);
  for (int n = 0; n < 3; ++n)
    for (int k = 0; k < 3; ++k) CHECK(centred[n][k] == (n == 0 ? p[k] : far[k]));

  DopplerMaskCentringParameters off;
  off.whole_radius_mm = 0;
  off.cut_radius_mm = 0;
  const auto same = centre_on_doppler_mask(doppler, 50, {p, p}, {cut_by({0, -1, 0}), cut_by({0, 0, 0})}, off, &report);
  CHECK(report.cut_moved + report.whole_moved == 0);
  CHECK(same[0] == p);
  CHECK(same[1] == p);
}

TEST_CASE("Doppler mask centring refuses bad input with a message", "[centring]") {
  const ScalarVolume doppler = cut_vessel(0);
  const std::array<double, 3> p{8, 5.3, 6.8};
  CHECK_THROWS_WITH(centre_on_doppler_mask(doppler, 50, {p, p}, {cut_by({0, -1, 0})}),
                    Catch::Contains("1 edge samples for 2 points"));
  DopplerMaskCentringParameters bad;
  bad.cut_radius_mm = -1;
  CHECK_THROWS_WITH(centre_on_doppler_mask(doppler, 50, {p}, {cut_by({0, -1, 0})}, bad),
                    Catch::Contains("cut_radius_mm = -1"));
  bad = {};
  bad.axis_radius_mm = 0;
  CHECK_THROWS_WITH(centre_on_doppler_mask(doppler, 50, {p}, {cut_by({0, -1, 0})}, bad),
                    Catch::Contains("axis_radius_mm = 0"));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH(centre_on_doppler_mask(doppler, 50, {{8, nan, 6}}, {cut_by({0, -1, 0})}),
                    Catch::Contains("point 0 is not finite"));
  ScalarVolume flat = doppler;
  flat.size = {40, 30, 1};
  flat.voxels.resize(40 * 30);
  CHECK_THROWS_WITH(centre_on_doppler_mask(flat, 50, {p}, {cut_by({0, -1, 0})}), Catch::Contains("Doppler volume"));
}
