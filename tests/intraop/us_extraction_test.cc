// intraop/us_extraction: the vessel points whose cross-section the sweep's edge cuts carry
// the edge's normal into the sweep; the others, a given skeleton and the switch-off carry
// none. Every point lies in the middle of its mask (along the edge for the cut ones).
#include "intraop/us_extraction.h"

#include <catch2/catch.hpp>

#include <cmath>

using namespace brainshift;

namespace {

constexpr double kSpacing = 0.5;
constexpr std::int64_t kSweepJ = 34;  // the sweep: j < kSweepJ (the edge at j = 33.5)

// 60 x 40 x 40 voxels; B-mode 50 in the sweep with a bright transducer face at k = 0, 0
// outside; Doppler: two vessels along i of radius 1.5 mm (flow 100, a weak halo of 10 out
// to 2.5 mm) at k = 20, one at j = 16 (7 mm from the edge), one at j = 34.5 (its axis
// 0.5 mm beyond the edge, where nothing is recorded: 1.5 mm of it is seen).
struct Scene {
  ScalarVolume doppler, bmode;
};

Scene scene() {
  const std::array<double, 16> X{kSpacing, 0, 0, -15, 0, kSpacing, 0, -10, 0, 0, kSpacing, 20, 0, 0, 0, 1};
  Scene s{make_volume<float>({60, 40, 40}, X, 0.f), make_volume<float>({60, 40, 40}, X, 0.f)};
  for (std::int64_t k = 0; k < 40; ++k)
    for (std::int64_t j = 0; j < kSweepJ; ++j)
      for (std::int64_t i = 0; i < 60; ++i) {
        s.bmode.at(i, j, k) = k == 0 ? 200.f : 50.f;
        if (i < 5 || i > 54) continue;
        for (double axis_j : {16.0, 34.5}) {
          const double r_mm = kSpacing * std::hypot(j - axis_j, k - 20.0);
          if (r_mm <= 2.5) s.doppler.at(i, j, k) = r_mm <= 1.5 ? 100.f : 10.f;
        }
      }
  return s;
}

}  // namespace

TEST_CASE("US extraction marks the vessel points the sweep's edge cuts with its inward normal", "[extraction]") {
  const Scene s = scene();
  const Parameters parameters;
  const UsExtraction x = extract_us_data(s.doppler, s.bmode, parameters);
  const Positions& points = x.data.vessel_points_mm;
  const Positions& normals = x.data.vessel_edge_normals;
  REQUIRE(points.rows() > 10);
  REQUIRE(normals.rows() == points.rows());
  const double edge_y = -10 + (kSweepJ - 0.5) * kSpacing;  // RAS y of the edge
  int cut = 0, whole = 0;
  for (Eigen::Index n = 0; n < points.rows(); ++n) {
    CAPTURE(points.row(n), normals.row(n));
    if (edge_y - points(n, 1) > 4) {  // the vessel 7 mm inside
      CHECK(normals.row(n).norm() == 0);
      if (points(n, 0) > -11 && points(n, 0) < 10)  // away from its ends: on the axis (j 16, k 20)
        CHECK(std::hypot(points(n, 1) - (-10 + 16 * kSpacing), points(n, 2) - 30.0) < 0.15);
      ++whole;
    } else if (points(n, 0) > -11 && points(n, 0) < 10) {  // the cut vessel, away from its ends
      CHECK(normals(n, 1) < -0.95);                   // into the sweep: -y
      CHECK(std::abs(points(n, 2) - 30.0) < 0.15);  // along the edge, the axis at k = 20
      ++cut;
    }
  }
  CHECK(cut >= 5);
  CHECK(whole >= 5);
  auto staged = [](const UsExtraction& e, const std::string& name) {
    bool found = false;
    for (const TimedStage& stage : e.stages) found = found || stage.name == name;
    return found;
  };
  CHECK(staged(x, "sweep edge"));
  CHECK(staged(x, "mask centring"));

  Parameters uncentred = parameters;
  uncentred.intraop.doppler_edge_centring_radius_mm = 0;
  uncentred.intraop.doppler_mask_centring_radius_mm = 0;
  const UsExtraction u = extract_us_data(s.doppler, s.bmode, uncentred);
  CHECK_FALSE(staged(u, "mask centring"));
  CHECK(u.data.vessel_edge_normals.rows() == points.rows());
  uncentred.intraop.doppler_edge_centring_radius_mm = 0.5;
  CHECK_THROWS_WITH(uncentred.validate(), Catch::Contains("intraop.doppler_edge_centring_radius_mm"));
  uncentred.intraop.doppler_edge_centring_radius_mm = 0;
  uncentred.intraop.doppler_mask_centring_radius_mm = 6;
  CHECK_THROWS_WITH(uncentred.validate(), Catch::Contains("intraop.doppler_mask_centring_radius_mm"));

  Parameters off = parameters;
  off.intraop.doppler_edge_one_sided = 0;
  CHECK(extract_us_data(s.doppler, s.bmode, off).data.vessel_edge_normals.rows() == 0);
  CHECK(extract_us_data(x.vessels, s.bmode, parameters).data.vessel_edge_normals.rows() == 0);  // a given skeleton

  off.intraop.doppler_edge_margin_mm = 6;
  CHECK_THROWS_WITH(off.validate(), Catch::Contains("intraop.doppler_edge_margin_mm"));
}
