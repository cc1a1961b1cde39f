#include "preop/phantom/label_numbers.h"
#include "preop/phantom/mra_rendering.h"
#include "test_case.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

namespace brainshift {
namespace {

float nearest_value(const ScalarVolume& v, const std::array<double, 3>& p) {
  const auto ijk = index_of_ras(v.X_ras_ijk, p);
  return v.at(std::llround(ijk[0]), std::llround(ijk[1]), std::llround(ijk[2]));
}

}  // namespace

// Brightest voxel of the 3 x 3 x 3 block around p.
float block_peak(const ScalarVolume& v, const std::array<double, 3>& p) {
  const auto ijk = index_of_ras(v.X_ras_ijk, p);
  float peak = 0;
  for (int dk = -1; dk <= 1; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        const std::int64_t i = std::llround(ijk[0]) + di, j = std::llround(ijk[1]) + dj, k = std::llround(ijk[2]) + dk;
        if (i >= 0 && j >= 0 && k >= 0 && i < v.size[0] && j < v.size[1] && k < v.size[2]) peak = std::max(peak, v.at(i, j, k));
      }
  return peak;
}

TEST_CASE("MRA is bright on the thick vessels, still visible on the thin ones, dim in the brain around them", "[mra]") {
  const auto& c = test::simulated_case(1);
  const MraOptions o;
  const ScalarVolume mra = render_mra(c.anatomy, c.tumor, c.tree, o, 1);
  REQUIRE(mra.size == c.anatomy.t1.size);
  CHECK(mra.X_ras_ijk == c.anatomy.t1.X_ras_ijk);
  int thick = 0, bright = 0, thin = 0, thin_visible = 0;
  for (std::size_t n = 0; n < c.tree.points_ras_mm.size(); ++n) {
    const auto& p = c.tree.points_ras_mm[n];
    if (c.tree.radii_mm[n] >= 1.0) {
      ++thick;
      bright += nearest_value(mra, p) > 0.5 * (o.background_brain + o.vessel_min);
    } else if (c.tree.radii_mm[n] < 0.6) {
      // The ellipsoid's 1.5 mm voxels: a 0.5 mm vessel covers at most pi 0.25 / 2.25 = 35%
      // of one, 0.35 (170 - 60) = 38 over the background at best. Visible: the block's
      // peak 3 noise sd over it (the peak of 27 noise-only voxels reaches 2 sd on average).
      ++thin;
      thin_visible += block_peak(mra, p) > o.background_brain + 3 * o.noise_sd;
    }
  }
  REQUIRE(thick > 10);
  REQUIRE(thin > 100);
  CAPTURE(thick, bright, thin, thin_visible);
  CHECK(bright > 0.9 * thick);
  CHECK(thin_visible > 0.9 * thin);
  // Brain voxels (not CSF): the median stays at the tissue background.
  std::vector<float> brain;
  for (std::int64_t v = 0; v < mra.voxel_count(); ++v) {
    if (c.anatomy.labels.voxels[v] == phantom_labels::kBrain && c.anatomy.t1.voxels[v] > c.anatomy.csf_t1_threshold) {
      brain.push_back(mra.voxels[v]);
    }
  }
  std::nth_element(brain.begin(), brain.begin() + brain.size() / 2, brain.end());
  CHECK(std::abs(brain[brain.size() / 2] - o.background_brain) < 3 * o.noise_sd);
}

TEST_CASE("MRA has other bright structures than the vessels, outside the brain too", "[mra]") {
  // The scalp shell: bright voxels with background label, outside the brain.
  const auto& c = test::simulated_case(1);
  const MraOptions o;
  const ScalarVolume mra = render_mra(c.anatomy, c.tumor, c.tree, o, 1);
  long bright_outside = 0;
  for (std::int64_t v = 0; v < mra.voxel_count(); ++v) {
    bright_outside += c.anatomy.labels.voxels[v] == phantom_labels::kBackground && mra.voxels[v] > 0.8 * o.scalp_value;
  }
  CHECK(bright_outside > 1000);
  // Deterministic per seed.
  CHECK(render_mra(c.anatomy, c.tumor, c.tree, o, 1).voxels == mra.voxels);
}

}  // namespace brainshift
