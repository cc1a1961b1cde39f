#include "preop/phantom/label_numbers.h"
#include "preop/phantom/tumor.h"
#include "test_anatomy.h"

#include <catch2/catch.hpp>

#include <cmath>

namespace brainshift {
namespace L = phantom_labels;

TEST_CASE("tumor is inserted under the cortex of its site, inside the brain", "[tumor]") {
  for (auto site : {TumorSite::kFrontal, TumorSite::kTemporal, TumorSite::kParietal}) {
    CAPTURE(to_string(site));
    Anatomy a = test::ellipsoid_anatomy();
    const TumorOptions options;
    const Tumor t = insert_tumor(a, site, options, 7);
    long tumor_voxels = 0;
    for (auto l : a.labels.voxels) tumor_voxels += l == L::kTumor;
    const double h = std::abs(a.labels.X_ras_ijk[0]);
    const double expected = 4.0 / 3.0 * M_PI * std::pow(options.mean_radius_mm, 3) / (h * h * h);
    CHECK(tumor_voxels > 0.5 * expected);
    CHECK(tumor_voxels < 1.6 * expected);
    CHECK(label_at(a.labels, t.centre_ras_mm) == L::kTumor);
    CHECK(t.centre_ras_mm[0] > a.midline_x_mm);  // right hemisphere
    // Its top stays below the cortex point.
    double depth = 0;
    for (int k = 0; k < 3; ++k) depth += std::pow(t.cortex_point_ras_mm[k] - t.centre_ras_mm[k], 2);
    CHECK(std::sqrt(depth) > options.mean_radius_mm);
  }
}

TEST_CASE("a left-hemisphere tumor sits in the left hemisphere, at the mirrored site", "[tumor]") {
  for (auto site : {TumorSite::kFrontal, TumorSite::kTemporal, TumorSite::kParietal}) {
    CAPTURE(to_string(site));
    Anatomy right_anatomy = test::ellipsoid_anatomy(), left_anatomy = test::ellipsoid_anatomy();
    TumorOptions left;
    left.hemisphere = Hemisphere::kLeft;
    const Tumor r = insert_tumor(right_anatomy, site, {}, 7);
    const Tumor l = insert_tumor(left_anatomy, site, left, 7);
    CHECK(l.centre_ras_mm[0] < left_anatomy.midline_x_mm);
    CHECK(l.cortex_point_ras_mm[0] < left_anatomy.midline_x_mm);
    CHECK(label_at(left_anatomy.labels, l.centre_ras_mm) == L::kTumor);
    // The ray is the mirror image: the cortex points sit at mirrored y and z (the jitter
    // draws are the same).
    CHECK(l.cortex_point_ras_mm[1] == Approx(r.cortex_point_ras_mm[1]).margin(3));
    CHECK(l.cortex_point_ras_mm[2] == Approx(r.cortex_point_ras_mm[2]).margin(3));
  }
  CHECK(parse_hemisphere("left") == Hemisphere::kLeft);
  CHECK_THROWS_WITH(parse_hemisphere("both"), Catch::Contains("unknown hemisphere 'both'"));
}

TEST_CASE("tumor radius stays within the irregularity bound", "[tumor]") {
  Anatomy a = test::ellipsoid_anatomy();
  TumorOptions o;
  o.irregularity = 0.3;
  const Tumor t = insert_tumor(a, TumorSite::kParietal, o, 3);
  for (int n = 0; n < 200; ++n) {
    const double z = -1 + 2 * (n + 0.5) / 200, phi = n * 2.39996;
    const std::array<double, 3> d{std::sqrt(1 - z * z) * std::cos(phi), std::sqrt(1 - z * z) * std::sin(phi), z};
    const double r = t.radius_mm(d);
    REQUIRE(r >= o.mean_radius_mm * (1 - o.irregularity) - 1e-9);
    REQUIRE(r <= o.mean_radius_mm * (1 + o.irregularity) + 1e-9);
  }
}

TEST_CASE("tumor site names parse and unknown ones are refused", "[tumor]") {
  CHECK(parse_tumor_site("temporal") == TumorSite::kTemporal);
  CHECK(to_string(parse_tumor_site("frontal")) == "frontal");
  CHECK_THROWS_WITH(parse_tumor_site("occipital"), Catch::Contains("occipital"));
}

}  // namespace brainshift
