// extract_probe_footprint (§5.2.2) on a synthetic B-mode sweep: a linear probe's swept box
// (30 x 24 mm face, 40 mm deep, tilted against the volume axes), Rayleigh speckle fading
// with depth, a bright near-field band under the face, and a smaller bright reflector on
// the far face.
#include "imaging/probe_footprint.h"

#include "core/point_decimation.h"
#include "imaging/image_grid.h"
#include "tests/imaging/synthetic_vessels.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <random>

using namespace brainshift;
using namespace brainshift::testing;

namespace {

const std::array<double, 3> kFaceCentre{1, 2, 20};

ScalarVolume make_bmode() {
  const std::array<std::int64_t, 3> size{110, 100, 120};
  const auto X = grid_matrix(size, {0.45, 0.5, 0.4}, {3, 1, 1}, {0.3, 1, 0.2}, 28.0);
  return render_bmode(tilted_probe(kFaceCentre), 15, 12, 40, size, X, 21u);
}

}  // namespace

TEST_CASE("footprint: the transducer face, flat, covered, beam direction into the sweep", "[footprint]") {
  const ScalarVolume bmode = make_bmode();
  const ProbeFrame probe = tilted_probe(kFaceCentre);
  const bool with_origin = GENERATE(false, true);
  CAPTURE(with_origin);
  FootprintOptions options;
  if (with_origin) options.probe_origin_ras_mm = {probe.origin_ras[0] - 10 * probe.w[0], probe.origin_ras[1] - 10 * probe.w[1],
                                                  probe.origin_ras[2] - 10 * probe.w[2]};
  const FootprintResult f = extract_probe_footprint(bmode, options);
  CAPTURE(f.threshold, f.boundary_voxels, f.candidate_voxels, f.bright_voxels, f.samples, f.components);
  REQUIRE(f.points_ras_mm.size() >= 3);
  CHECK(f.automatic);
  // Every point on the face (w within about a voxel of 0, inside the 30 x 24 mm rectangle).
  // Without the probe origin the rim of the side walls along the bright near-field band
  // (1.5 mm deep), and bright speckle joined to it (join distance 2.5 mm), belong to the
  // same bright patch; facing the origin, the side walls drop.
  const double depth_tolerance_mm = with_origin ? 0.75 : 1.5 + 2.5;
  double mean_depth_mm = 0;
  double u_min = 1e9, u_max = -1e9, v_min = 1e9, v_max = -1e9;
  for (const auto& p : f.points_ras_mm) {
    const auto q = probe.local(p);
    CHECK(std::abs(q[2]) <= depth_tolerance_mm);
    mean_depth_mm += std::abs(q[2]) / static_cast<double>(f.points_ras_mm.size());
    CHECK(std::abs(q[0]) <= 15.5);
    CHECK(std::abs(q[1]) <= 12.5);
    u_min = std::min(u_min, q[0]);
    u_max = std::max(u_max, q[0]);
    v_min = std::min(v_min, q[1]);
    v_max = std::max(v_max, q[1]);
  }
  CHECK(mean_depth_mm <= (with_origin ? 0.5 : 0.75));
  // The whole face: extent within 2 mm of the rectangle's.
  CHECK(u_max - u_min >= 26);
  CHECK(v_max - v_min >= 20);
  // 1 mm samples of a 720 mm^2 face: between 720 / (pi 1^2) and 720 / (pi 0.5^2) points.
  CHECK(f.points_ras_mm.size() >= 200);
  CHECK(f.points_ras_mm.size() <= 920);
  const double cosine = f.beam_direction_ras[0] * probe.w[0] + f.beam_direction_ras[1] * probe.w[1] +
                        f.beam_direction_ras[2] * probe.w[2];
  CHECK(cosine >= std::cos(3 * M_PI / 180));
  // More than one bright patch existed (noise, far reflector) when no origin was given.
  if (!with_origin) CHECK(f.components >= 2);
  if (with_origin) CHECK(f.candidate_voxels < f.boundary_voxels / 2);

  // Decimated for the engine at 1 point / 10 mm (§5.2.3): a handful of points on the face.
  const auto kept = decimate_points(f.points_ras_mm, 10.0);
  CHECK(kept.size() >= 4);  // 720 mm^2 / (pi 10^2) = 2.3 discs cover it; corners need more
  CHECK(kept.size() <= 12);  // disjoint 5 mm discs in the face grown by 5 mm: 40 x 34 / (pi 25)
}

TEST_CASE("footprint: an operator threshold overrides, determinism", "[footprint]") {
  const ScalarVolume bmode = make_bmode();
  FootprintOptions options;
  options.threshold = 150.f;
  const FootprintResult a = extract_probe_footprint(bmode, options), b = extract_probe_footprint(bmode, options);
  CHECK_FALSE(a.automatic);
  CHECK(a.threshold == 150.f);
  CHECK(a.points_ras_mm == b.points_ras_mm);
  CHECK(a.beam_direction_ras == b.beam_direction_ras);
  // Above the near-field band, only the far reflector remains: the largest patch moves there.
  options.threshold = 280.f;  // band: 200 + Rayleigh(20) > 280 for 1 voxel in 3000
  const FootprintResult far = extract_probe_footprint(bmode, options);
  for (const auto& p : far.points_ras_mm) CHECK(tilted_probe(kFaceCentre).local(p)[2] > 38);
}

TEST_CASE("footprint: errors for an empty volume, no bright boundary, bad options", "[footprint]") {
  const std::array<std::int64_t, 3> size{20, 20, 20};
  const auto X = grid_matrix(size, {0.5, 0.5, 0.5}, {0, 0, 0}, {0, 0, 1}, 0.0);
  REQUIRE_THROWS_WITH(extract_probe_footprint(make_volume<float>(size, X)), Catch::Contains("empty (none of its 8000 voxels"));
  const ScalarVolume bmode = make_bmode();
  FootprintOptions high;
  high.threshold = 1e4f;
  REQUIRE_THROWS_WITH(extract_probe_footprint(bmode, high),
                      Catch::Contains("no probe footprint found: no boundary voxel reaches the threshold") &&
                          Catch::Contains("operator threshold 10000"));
  FootprintOptions bad;
  bad.join_distance_mm = 0.5;
  REQUIRE_THROWS_WITH(extract_probe_footprint(bmode, bad), Catch::Contains("join_distance_mm = 0.5 (need > sample_spacing_mm = 1)"));
  bad = {};
  bad.probe_origin_ras_mm = {0, NAN, 0};
  REQUIRE_THROWS_WITH(extract_probe_footprint(bmode, bad), Catch::Contains("probe_origin_ras_mm[1] = nan"));
  // Scattered single bright voxels on a dark boundary: no patch of 3 samples.
  ScalarVolume specks = make_volume<float>(size, X, 10.f);
  specks.at(0, 5, 5) = specks.at(19, 10, 3) = specks.at(7, 0, 12) = 100.f;
  FootprintOptions t;
  t.threshold = 50.f;
  REQUIRE_THROWS_WITH(extract_probe_footprint(specks, t), Catch::Contains("fewer than 3 samples"));
}
