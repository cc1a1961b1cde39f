#include "preop/phantom/freehand_sweep.h"

#include "preop/phantom/ultrasound_simulation.h"
#include "reconstruction/volume_reconstruction.h"
#include "test_case.h"

#include <Eigen/Geometry>
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

namespace brainshift {
namespace {

using RowMajor4d = Eigen::Matrix<double, 4, 4, Eigen::RowMajor>;

Eigen::Matrix4d matrix(const Matrix4Rows& m) { return Eigen::Map<const RowMajor4d>(m.data()); }

UltrasoundOptions test_ultrasound() {
  UltrasoundOptions o;
  o.voxel_mm = 0.5;  // the coarse end of a reconstructed sweep, to keep the tests fast
  return o;
}

// Only the vessels bright in the Doppler: no flashes, no false blobs.
UltrasoundOptions vessels_only() {
  UltrasoundOptions o = test_ultrasound();
  o.flash_count = 0;
  o.false_blob_count = 0;
  return o;
}

// Nothing random on top of the anatomy: vessels only, no Doppler noise.
UltrasoundOptions noiseless() {
  UltrasoundOptions o = vessels_only();
  o.doppler_noise_sd = 0;
  return o;
}

// A steady hand and a perfect tracker.
FreehandSweepOptions still_sweep() {
  FreehandSweepOptions o;
  o.tremor_translation_mm = 0;
  o.tremor_rotation_deg = 0;
  o.tracking_noise_mm = 0;
  o.tracking_noise_deg = 0;
  o.dropped_tracking_fraction = 0;
  return o;
}

const FreehandSweep& default_sweep() {  // vessels only, the default hand and tracker
  static const FreehandSweep sweep = [] {
    const auto& c = test::simulated_case(1);
    return simulate_freehand_sweep(c.anatomy, *c.truth, c.tree, vessels_only(), {}, 1);
  }();
  return sweep;
}

const FreehandSweep& still_noiseless_sweep() {
  static const FreehandSweep sweep = [] {
    const auto& c = test::simulated_case(1);
    return simulate_freehand_sweep(c.anatomy, *c.truth, c.tree, noiseless(), still_sweep(), 1);
  }();
  return sweep;
}

// RAS position of pixel (c, r) of a frame: ReferenceToRas * ProbeToReference * ImageToProbe * (c, r, 0, 1).
Eigen::Vector3d pixel_ras(const FreehandSweep& sweep, const Matrix4Rows& probe_to_reference, int c, int r) {
  const Eigen::Vector4d p =
      matrix(sweep.reference_to_ras) * matrix(probe_to_reference) * matrix(sweep.image_to_probe) * Eigen::Vector4d(c, r, 0, 1);
  return p.head<3>();
}

// The true deformed tree as capsules (the forward map of the rest tree; its pieces that
// the Doppler drops are included, which only makes the distances smaller).
struct Capsule {
  Eigen::Vector3d a, b;
  double radius_mm;
};

// deformed false: the tree at rest, the baseline a wrong geometry would match.
std::vector<Capsule> vessels(const test::SimulatedCase& c, bool deformed = true) {
  std::vector<Eigen::Vector3d> moved;
  for (const auto& p : c.tree.points_ras_mm) {
    const Eigen::Vector3d x(p[0], p[1], p[2]);
    moved.push_back(deformed ? c.truth->forward(x) : x);
  }
  std::vector<Capsule> capsules;
  for (const auto& e : c.tree.edges) {
    capsules.push_back({moved[e[0]], moved[e[1]], 0.5 * (c.tree.radii_mm[e[0]] + c.tree.radii_mm[e[1]])});
  }
  return capsules;
}

// Distance (mm) from p to the nearest capsule's surface, 0 inside one.
double distance_to_vessels(const std::vector<Capsule>& capsules, const Eigen::Vector3d& p) {
  double best = 1e300;
  for (const Capsule& s : capsules) {
    const Eigen::Vector3d ab = s.b - s.a;
    const double t = ab.squaredNorm() > 0 ? std::clamp((p - s.a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
    best = std::min(best, std::max(0.0, (p - s.a - t * ab).norm() - s.radius_mm));
  }
  return best;
}

// How far beyond a vessel's radius a Doppler value above `threshold` can lie: the vessel
// thickening plus the Gaussian edge down to the threshold from the brightest tube value
// doppler_value (tube_painter.h: value exp(-out^2 / (2 blur^2)) >= threshold), the noise
// left aside (the callers ask for a high quantile).
double doppler_reach_mm(const UltrasoundOptions& o, double threshold) {
  return o.vessel_thickening_mm + o.doppler_blur_mm * std::sqrt(2 * std::log(o.doppler_value / threshold));
}

double quantile(std::vector<double> values, double q) {
  REQUIRE(!values.empty());
  const std::size_t n = std::min(values.size() - 1, static_cast<std::size_t>(q * values.size()));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(n), values.end());
  return values[n];
}

// A Doppler value well above the noise (|N(0, 6)| > 60 is a 10 sd event), below the
// vessels' cores (doppler_value 200 x 0.7 x exp(-0.012 x 30 mm) = 98 for a thin vessel 30 mm deep).
constexpr double kBright = 60;

}  // namespace

TEST_CASE("a still frame at a 3D grid slice's elevation is that slice: same pixels, same place", "[sweep]") {
  // The renderer on a (columns, 1, rows) grid at the pose of slice j renders what the 3D
  // acquisition renders on slice j; without noise, flashes and blobs only the 8-bit
  // rounding, the per-frame footprint noise and floating-point differences in the rest
  // positions (a label flips at a boundary) remain.
  const auto& c = test::simulated_case(1);
  const UltrasoundOptions o = noiseless();
  const UltrasoundAcquisition us = simulate_ultrasound(c.anatomy, *c.truth, c.tree, o, 1);
  const FreehandSweep& sweep = still_noiseless_sweep();
  const auto& size = us.bmode.size;
  // A frame whose elevation is a slice's: v_j = (j - (n_j - 1) / 2) h.
  int frame = -1;
  std::int64_t slice = -1;
  for (std::size_t f = 0; f < sweep.elevation_mm.size() && frame < 0; ++f) {
    const double j = sweep.elevation_mm[f] / o.voxel_mm + 0.5 * (size[1] - 1);
    if (std::abs(j - std::round(j)) < 1e-9 && sweep.elevation_mm[f] > -5) frame = static_cast<int>(f), slice = std::llround(j);
  }
  REQUIRE(frame >= 0);
  CAPTURE(frame, slice, sweep.elevation_mm[frame]);
  const TrackedFrame& b = sweep.bmode[frame];
  const TrackedFrame& d = sweep.doppler[frame];
  REQUIRE(b.columns == size[0]);
  REQUIRE(b.rows == size[2]);
  // The pose chain puts pixel (c, r) at voxel (c, j, r) (exactly but for rounding).
  double place_error = 0;
  for (int col : {0, b.columns / 2, b.columns - 1}) {
    for (int row : {0, b.rows / 2, b.rows - 1}) {
      const auto voxel = us.bmode.ras_of_index(col, double(slice), row);
      place_error = std::max(place_error, (pixel_ras(sweep, sweep.true_probe_to_reference[frame], col, row) -
                                           Eigen::Vector3d(voxel[0], voxel[1], voxel[2])).norm());
    }
  }
  CHECK(place_error < 1e-6);
  CHECK(sweep.probe_to_reference[frame].matrix == sweep.true_probe_to_reference[frame]);  // no tracking noise

  // Pixels: the swept region, B-mode below the footprint layer, Doppler.
  const auto footprint_rows = static_cast<int>(std::ceil(o.footprint_mm / o.voxel_mm));
  long swept = 0, region_differs = 0, bmode_compared = 0, bmode_differs = 0, doppler_bright = 0, doppler_differs = 0;
  for (int col = 0; col < b.columns; ++col) {
    int face = -1;
    for (int row = 0; row < b.rows; ++row) {
      const std::size_t p = static_cast<std::size_t>(row) * b.columns + col;
      const float bmode_3d = us.bmode.at(col, slice, row), doppler_3d = us.doppler.at(col, slice, row);
      const bool in_frame = b.pixels[p] > 0, in_3d = bmode_3d > 0;
      swept += in_frame;
      region_differs += in_frame != in_3d;
      if (in_frame && face < 0) face = row;
      if (in_frame && in_3d && row >= face + footprint_rows) {
        ++bmode_compared;
        bmode_differs += std::abs(b.pixels[p] - bmode_3d) > 1;  // 8-bit rounding: 0.5
      }
      doppler_bright += doppler_3d > kBright;
      doppler_differs += std::abs(d.pixels[p] - doppler_3d) > 1;
    }
  }
  CAPTURE(swept, region_differs, bmode_compared, bmode_differs, doppler_bright, doppler_differs);
  REQUIRE(swept > 5000);
  REQUIRE(doppler_bright > 50);  // the slice crosses vessels: the Doppler comparison is not vacuous
  CHECK(region_differs < 0.005 * swept);
  CHECK(bmode_differs < 0.01 * bmode_compared);
  CHECK(doppler_differs < 0.005 * swept);
}

TEST_CASE("bright Doppler pixels lie on the true deformed vessels where the frames' poses put them", "[sweep]") {
  const auto& c = test::simulated_case(1);
  const FreehandSweep& sweep = default_sweep();
  const std::vector<Capsule> deformed = vessels(c), rest = vessels(c, false);
  const double reach = doppler_reach_mm(vessels_only(), kBright);
  // Every 7th bright pixel (several thousand), through the true and the reported pose.
  std::vector<double> true_distance, reported_distance, rest_distance;
  long bright = 0;
  for (std::size_t f = 0; f < sweep.doppler.size(); ++f) {
    const TrackedFrame& frame = sweep.doppler[f];
    if (!frame.pose_valid) continue;
    for (int r = 0; r < frame.rows; ++r) {
      for (int col = 0; col < frame.columns; ++col) {
        if (frame.pixels[static_cast<std::size_t>(r) * frame.columns + col] <= kBright || bright++ % 7 != 0) continue;
        const Eigen::Vector3d reported = pixel_ras(sweep, sweep.probe_to_reference[f].matrix, col, r);
        true_distance.push_back(distance_to_vessels(deformed, pixel_ras(sweep, sweep.true_probe_to_reference[f], col, r)));
        reported_distance.push_back(distance_to_vessels(deformed, reported));
        rest_distance.push_back(distance_to_vessels(rest, reported));
      }
    }
  }
  REQUIRE(true_distance.size() > 1000);
  const double true_median = quantile(true_distance, 0.5), true_99 = quantile(true_distance, 0.99),
               reported_median = quantile(reported_distance, 0.5), reported_95 = quantile(reported_distance, 0.95),
               rest_median = quantile(rest_distance, 0.5);
  CAPTURE(bright, reach, true_median, true_99, reported_median, reported_95, rest_median);
  // Rendered at the true pose: within the Doppler's reach of a vessel (+ half a pixel).
  CHECK(true_99 < reach + 0.25);
  // Reported poses are off by the tracking noise (0.1 mm, 0.1 deg per axis: ~0.2 mm at
  // the probe origin, ~0.2 mm more 70 mm deep): a few tenths more.
  CHECK(reported_median < true_median + 0.3);
  CHECK(reported_95 < reach + 0.5);
  // Baseline: the tree at rest, 4-7 mm away under the craniotomy, is not where they are.
  CHECK(rest_median > 3 * reported_median);
}

TEST_CASE("reported poses differ from the true ones by the tracking noise, the tremor stays within its amplitude",
          "[sweep]") {
  const FreehandSweep& shaky = default_sweep();
  const FreehandSweep& still = still_noiseless_sweep();
  const FreehandSweepOptions o;
  REQUIRE(shaky.true_probe_to_reference.size() == still.true_probe_to_reference.size());
  double translation2 = 0, rotation2 = 0, largest_translation = 0, largest_rotation = 0;
  double tremor_translation = 0, tremor_rotation_deg = 0;
  int valid = 0;
  for (std::size_t f = 0; f < shaky.true_probe_to_reference.size(); ++f) {
    const Eigen::Isometry3d truth(matrix(shaky.true_probe_to_reference[f]));
    // Tremor: against the steady hand, per probe axis (probe x, y, z = u, w, -v).
    const Eigen::Isometry3d nominal(matrix(still.true_probe_to_reference[f]));
    const Eigen::Isometry3d tremor = nominal.inverse() * truth;
    tremor_translation = std::max(tremor_translation, tremor.translation().cwiseAbs().maxCoeff());
    tremor_rotation_deg = std::max(tremor_rotation_deg, Eigen::AngleAxisd(tremor.linear()).angle() * 180 / M_PI);
    if (!shaky.probe_to_reference[f].valid) continue;
    ++valid;
    const Eigen::Isometry3d error = truth.inverse() * Eigen::Isometry3d(matrix(shaky.probe_to_reference[f].matrix));
    const double t = error.translation().norm(), angle_deg = Eigen::AngleAxisd(error.linear()).angle() * 180 / M_PI;
    translation2 += t * t;
    rotation2 += angle_deg * angle_deg;
    largest_translation = std::max(largest_translation, t);
    largest_rotation = std::max(largest_rotation, angle_deg);
  }
  REQUIRE(valid > 100);
  const double rms_translation = std::sqrt(translation2 / valid), rms_rotation = std::sqrt(rotation2 / valid);
  CAPTURE(rms_translation, rms_rotation, largest_translation, largest_rotation, tremor_translation, tremor_rotation_deg);
  // Three axes of sd s: an rms of s sqrt(3) (within 20%: ~130 frames give ~4% spread),
  // none beyond 5 s sqrt(3) (chi with 3 degrees of freedom: p < 1e-5).
  CHECK(rms_translation == Approx(o.tracking_noise_mm * std::sqrt(3.0)).epsilon(0.2));
  CHECK(rms_rotation == Approx(o.tracking_noise_deg * std::sqrt(3.0)).epsilon(0.2));
  CHECK(largest_translation < 5 * o.tracking_noise_mm * std::sqrt(3.0));
  CHECK(largest_rotation < 5 * o.tracking_noise_deg * std::sqrt(3.0));
  // The tremor is there and bounded: each translation (along the nominal axes, so the
  // probe origin's coordinates in the nominal probe frame) within A; three rotations of at
  // most A each compose to at most 3 A.
  CHECK(tremor_translation > 0.3 * o.tremor_translation_mm);
  CHECK(tremor_translation < o.tremor_translation_mm + 1e-9);
  CHECK(tremor_rotation_deg > 0.3 * o.tremor_rotation_deg);
  CHECK(tremor_rotation_deg < 3 * o.tremor_rotation_deg);
}

TEST_CASE("frames without tracking are flagged in both streams and skipped by the reconstruction", "[sweep]") {
  const auto& c = test::simulated_case(1);
  UltrasoundOptions us = test_ultrasound();
  us.sweep_mm = 10;  // 41 frames
  FreehandSweepOptions o;
  o.dropped_tracking_fraction = 0.25;
  const FreehandSweep sweep = simulate_freehand_sweep(c.anatomy, *c.truth, c.tree, us, o, 1);
  const int n = static_cast<int>(sweep.bmode.size());
  REQUIRE(n == 41);
  int dropped = 0;
  for (int f = 0; f < n; ++f) {
    CAPTURE(f);
    const bool valid = sweep.probe_to_reference[f].valid;
    CHECK(sweep.bmode[f].pose_valid == valid);
    CHECK(sweep.doppler[f].pose_valid == valid);
    if (!valid) CHECK(sweep.probe_to_reference[f].matrix == kIdentity4);
    CHECK(sweep.bmode[f].timestamp_s == Approx(o.start_time_s + f / o.frame_rate_hz));
    dropped += !valid;
  }
  CAPTURE(dropped);
  CHECK(dropped == sweep.dropped_frames);
  // Binomial(41, 0.25): mean 10.25, sd 2.8.
  CHECK(dropped >= 3);
  CHECK(dropped <= 18);
  ReconstructionReport report;
  usable_frames(sweep.doppler, {}, &report);
  CHECK(report.skipped_invalid_pose == dropped);
  CHECK(report.frames_used == n - dropped);
}

TEST_CASE("the same seed gives the same sweep, another seed another one", "[sweep]") {
  const auto& c = test::simulated_case(1);
  UltrasoundOptions us = test_ultrasound();
  us.sweep_mm = 4;  // 17 frames
  const FreehandSweep a = simulate_freehand_sweep(c.anatomy, *c.truth, c.tree, us, {}, 5);
  const FreehandSweep b = simulate_freehand_sweep(c.anatomy, *c.truth, c.tree, us, {}, 5);
  const FreehandSweep other = simulate_freehand_sweep(c.anatomy, *c.truth, c.tree, us, {}, 6);
  REQUIRE(a.bmode.size() == 17);
  REQUIRE(b.bmode.size() == a.bmode.size());
  for (std::size_t f = 0; f < a.bmode.size(); ++f) {
    CAPTURE(f);
    CHECK(a.bmode[f].pixels == b.bmode[f].pixels);
    CHECK(a.doppler[f].pixels == b.doppler[f].pixels);
    CHECK(a.probe_to_reference[f].matrix == b.probe_to_reference[f].matrix);
    CHECK(a.true_probe_to_reference[f] == b.true_probe_to_reference[f]);
  }
  CHECK(a.reference_to_ras == b.reference_to_ras);
  CHECK(other.reference_to_ras != a.reference_to_ras);
  CHECK(other.true_probe_to_reference[0] != a.true_probe_to_reference[0]);
  CHECK(other.bmode[8].pixels != a.bmode[8].pixels);
}

TEST_CASE("a sweep reconstructed into a volume has its Doppler maxima on the true deformed vessels", "[sweep]") {
  const auto& c = test::simulated_case(1);
  const FreehandSweep& sweep = default_sweep();
  ReconstructionOptions options;
  options.spacing_mm = 0.5;
  ReconstructionReport report;
  const ScalarVolume doppler = reconstruct_volume(sweep.doppler, sweep.reference_to_ras, Compounding::kMax, options, &report);
  CHECK(report.frames_used == static_cast<int>(sweep.doppler.size()) - sweep.dropped_frames);
  const std::vector<Capsule> deformed = vessels(c), rest = vessels(c, false);
  std::vector<double> distance, rest_distance;
  long bright = 0;
  for (std::int64_t k = 0; k < doppler.size[2]; ++k) {
    for (std::int64_t j = 0; j < doppler.size[1]; ++j) {
      for (std::int64_t i = 0; i < doppler.size[0]; ++i) {
        if (doppler.at(i, j, k) <= kBright || bright++ % 5 != 0) continue;
        const auto p = doppler.ras_of_index(double(i), double(j), double(k));
        distance.push_back(distance_to_vessels(deformed, {p[0], p[1], p[2]}));
        rest_distance.push_back(distance_to_vessels(rest, {p[0], p[1], p[2]}));
      }
    }
  }
  REQUIRE(distance.size() > 1000);
  const double median = quantile(distance, 0.5), q95 = quantile(distance, 0.95), rest_median = quantile(rest_distance, 0.5);
  const double reach = doppler_reach_mm(vessels_only(), kBright);
  CAPTURE(bright, median, q95, reach, rest_median);
  // The maximum over frames keeps the Doppler's reach; the nearest-neighbour voxels add up
  // to half a 0.5 mm voxel diagonal (0.43 mm), the tracking noise a few tenths.
  const double bound = reach + 0.43 + 0.5;
  CHECK(q95 < bound);
  CHECK(median < 0.5 * bound);  // most lie much closer
  CHECK(rest_median > 3 * median);  // baseline: the tree at rest
}

TEST_CASE("sweep options out of range are refused by name", "[sweep]") {
  const auto& c = test::simulated_case(1);
  FreehandSweepOptions o;
  o.frame_rate_hz = 0;
  CHECK_THROWS_WITH(simulate_freehand_sweep(c.anatomy, *c.truth, c.tree, test_ultrasound(), o, 1),
                    Catch::Contains("frame_rate_hz = 0"));
  o = {};
  o.dropped_tracking_fraction = 1;
  CHECK_THROWS_WITH(validate_freehand_sweep_options(o), Catch::Contains("dropped_tracking_fraction = 1"));
  o = {};
  o.sweep_speed_mm_per_s = 1e-3;  // 1 um/s at 30 Hz: a million frames over the 34 mm, more than the 20000 allowed
  CHECK_THROWS_WITH(simulate_freehand_sweep(c.anatomy, *c.truth, c.tree, test_ultrasound(), o, 1),
                    Catch::Contains("sweep_speed_mm_per_s"));
  UltrasoundOptions bad_us = test_ultrasound();
  bad_us.voxel_mm = 0;
  CHECK_THROWS_WITH(simulate_freehand_sweep(c.anatomy, *c.truth, c.tree, bad_us, {}, 1), Catch::Contains("voxel_mm = 0"));
}

}  // namespace brainshift
