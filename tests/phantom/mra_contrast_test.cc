// The MRA's vessel contrast against radius (issue 13): partial volume at the MRA voxel
// size (tube_painter.h: PartialVolumeTubes) and the radius-dependent flow brightness
// (mra_rendering.h) make thin vessels dimmer than thick ones, and a 0.5 mm-radius vessel
// in a 1 mm voxel still stands clear of the brain background.
#include "preop/phantom/label_numbers.h"
#include "preop/phantom/mra_rendering.h"
#include "preop/phantom/tube_painter.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

namespace brainshift {
namespace {

constexpr std::int64_t kGrid = 48;  // voxels per axis, 1 mm, RAS = index

std::array<double, 16> unit_grid() { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1}; }

// A uniform block of brain (T1 100, above the CSF threshold) 8 voxels inside a 48^3 grid of
// 1 mm voxels; the midline far outside, so no sinus is drawn.
Anatomy block_anatomy() {
  Anatomy a;
  a.name = "block";
  a.t1 = make_volume<float>({kGrid, kGrid, kGrid}, unit_grid(), 0.0f);
  a.labels = make_volume<std::uint16_t>({kGrid, kGrid, kGrid}, unit_grid(), phantom_labels::kBackground);
  for (std::int64_t k = 8; k < kGrid - 8; ++k)
    for (std::int64_t j = 8; j < kGrid - 8; ++j)
      for (std::int64_t i = 8; i < kGrid - 8; ++i) {
        a.labels.at(i, j, k) = phantom_labels::kBrain;
        a.t1.at(i, j, k) = 100;
      }
  a.midline_x_mm = -1000;
  a.centre_ras_mm = {24, 24, 24};
  a.csf_t1_threshold = 50;
  return a;
}

// A straight vessel of one radius, nodes 1 mm apart, oblique to the grid so that its axis
// meets the voxels at every alignment.
SkeletonGraph straight_vessel(double radius_mm) {
  SkeletonGraph g;
  const std::array<double, 3> a{13.2, 15.1, 12.7}, b{34.9, 31.3, 36.2};
  const double length = std::sqrt((b[0] - a[0]) * (b[0] - a[0]) + (b[1] - a[1]) * (b[1] - a[1]) + (b[2] - a[2]) * (b[2] - a[2]));
  const int n = static_cast<int>(std::floor(length));
  for (int s = 0; s <= n; ++s) {
    const double t = s / length;
    g.points_ras_mm.push_back({a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), a[2] + t * (b[2] - a[2])});
    g.radii_mm.push_back(radius_mm);
    if (s > 0) g.edges.push_back({s - 1, s});
  }
  return g;
}

// Peak contrast of the vessel: per node (3 mm or more from either end) the brightest voxel
// within 1.5 mm of it, less the brain background; the mean over the nodes.
double peak_contrast(const ScalarVolume& mra, const SkeletonGraph& vessel, float background) {
  double sum = 0;
  int nodes = 0;
  for (std::size_t n = 3; n + 3 < vessel.points_ras_mm.size(); ++n) {
    const auto& p = vessel.points_ras_mm[n];
    float peak = 0;
    for (std::int64_t k = std::llround(p[2]) - 2; k <= std::llround(p[2]) + 2; ++k)
      for (std::int64_t j = std::llround(p[1]) - 2; j <= std::llround(p[1]) + 2; ++j)
        for (std::int64_t i = std::llround(p[0]) - 2; i <= std::llround(p[0]) + 2; ++i) {
          const double d2 = (i - p[0]) * (i - p[0]) + (j - p[1]) * (j - p[1]) + (k - p[2]) * (k - p[2]);
          if (d2 <= 1.5 * 1.5) peak = std::max(peak, mra.at(i, j, k));
        }
    sum += peak - background;
    ++nodes;
  }
  REQUIRE(nodes > 10);
  return sum / nodes;
}

}  // namespace

TEST_CASE("partial volume: a tube's voxel fractions sum to its cross-section area at any alignment", "[mra]") {
  // A tube along i at (j, k) = (24 + dj, 24 + dk), 1 mm voxels: in the plane i = 24 the
  // fractions of the voxels sum to pi r^2 / (1 mm^2). The 4 x 4 sampling per cross-section
  // makes each fraction a multiple of 1/16 of the voxel: tolerance 6% of the area, and
  // 0.06 for r = 0.5 (one sample of 16 is 0.0625).
  const double r = GENERATE(0.5, 1.0, 2.0);
  const double offset = GENERATE(0.0, 0.25, 0.5);
  CAPTURE(r, offset);
  PartialVolumeTubes tubes({kGrid, kGrid, kGrid}, unit_grid());
  tubes.add({4, 24 + offset, 24 + offset}, {44, 24 + offset, 24 + offset}, r, 1.0f);
  double area = 0, largest = 0;
  for (std::int64_t k = 18; k <= 30; ++k)
    for (std::int64_t j = 18; j <= 30; ++j) {
      area += tubes.fraction(24, j, k);
      largest = std::max(largest, tubes.fraction(24, j, k));
    }
  CHECK(area == Approx(M_PI * r * r).epsilon(r < 1 ? 0.08 : 0.06));
  if (r == 0.5 && offset == 0.0) CHECK(largest == Approx(M_PI / 4).margin(0.06));  // centred: pi/4 of the voxel
  if (r == 0.5 && offset == 0.5) CHECK(largest == Approx(M_PI / 16).margin(0.02));  // on a corner: a quarter of that
  if (r == 2.0) CHECK(largest == 1.0);
}

TEST_CASE("MRA contrast falls with the vessel radius, and a 0.5 mm vessel stays above the background", "[mra]") {
  // No noise and no blobs: the contrast is the rendering's alone. Expected, 1 mm voxels,
  // background 60: r = 2 fills whole voxels at the flow brightness 240 (contrast 180);
  // r = 1 nearly fills the best voxel at 170 + 70 (0.5 / 1.5) = 193; r = 0.5 covers at
  // most pi/4 of a voxel, less where its axis passes off the voxel centres, at 170, so
  // its mean peak is about half of 110.
  const Anatomy anatomy = block_anatomy();
  MraOptions o;
  o.noise_sd = 0;
  o.blob_count = 0;
  const Tumor no_tumor;
  double contrast[3];
  const double radii[3] = {0.5, 1.0, 2.0};
  for (int n = 0; n < 3; ++n) {
    const SkeletonGraph vessel = straight_vessel(radii[n]);
    contrast[n] = peak_contrast(render_mra(anatomy, no_tumor, vessel, o, 1), vessel, o.background_brain);
  }
  CAPTURE(contrast[0], contrast[1], contrast[2]);
  CHECK(contrast[0] < contrast[1]);
  CHECK(contrast[1] < contrast[2]);
  // Full voxels at r = 2: the flow brightness over the background, within 2%.
  CHECK(contrast[2] == Approx(flow_brightness(o, 2.0) - o.background_brain).epsilon(0.02));
  // Partial volume at r = 0.5: below pi/4 of the full contrast ...
  CHECK(contrast[0] < M_PI / 4 * (flow_brightness(o, 0.5) - o.background_brain));
  // ... and still 4 noise sd of the default MRA (8) above the background.
  CHECK(contrast[0] > 4 * MraOptions{}.noise_sd);
}

}  // namespace brainshift
