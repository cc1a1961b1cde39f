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

TEST_CASE("MRA is bright on the thick vessels and dim in the brain around them", "[mra]") {
  const auto& c = test::simulated_case(1);
  const MraOptions o;
  const ScalarVolume mra = render_mra(c.anatomy, c.tumor, c.tree, o, 1);
  REQUIRE(mra.size == c.anatomy.t1.size);
  CHECK(mra.X_ras_ijk == c.anatomy.t1.X_ras_ijk);
  int thick = 0, bright = 0;
  for (std::size_t n = 0; n < c.tree.points_ras_mm.size(); ++n) {
    if (c.tree.radii_mm[n] < 1.0) continue;
    ++thick;
    bright += nearest_value(mra, c.tree.points_ras_mm[n]) > 0.5 * (o.background_brain + o.vessel_min);
  }
  REQUIRE(thick > 10);
  CHECK(bright > 0.9 * thick);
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
