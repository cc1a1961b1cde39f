#include "preop/phantom/label_numbers.h"
#include "preop/phantom/ultrasound_simulation.h"
#include "test_case.h"

#include <catch2/catch.hpp>

#include <cmath>

namespace brainshift {
namespace {

Eigen::Vector3d vec(const std::array<double, 3>& p) { return {p[0], p[1], p[2]}; }

UltrasoundOptions test_options() {
  UltrasoundOptions o;
  o.voxel_mm = 0.5;  // the coarse end of a reconstructed sweep, to keep the test fast
  return o;
}

const UltrasoundAcquisition& acquisition() {
  static const UltrasoundAcquisition us = [] {
    const auto& c = test::simulated_case(1);
    return simulate_ultrasound(c.anatomy, *c.truth, c.tree, test_options(), 1);
  }();
  return us;
}

float value_at(const ScalarVolume& v, const Eigen::Vector3d& p) {
  const auto ijk = index_of_ras(v.X_ras_ijk, {p.x(), p.y(), p.z()});
  std::array<std::int64_t, 3> n;
  for (int a = 0; a < 3; ++a) {
    n[a] = std::llround(ijk[a]);
    if (n[a] < 0 || n[a] >= v.size[a]) return 0;
  }
  return v.at(n[0], n[1], n[2]);
}

}  // namespace

TEST_CASE("US grid is oblique, probe-aligned, with the asked voxel size", "[ultrasound]") {
  const auto& us = acquisition();
  const auto& c = test::simulated_case(1);
  const auto& X = us.bmode.X_ras_ijk;
  CHECK(us.doppler.X_ras_ijk == X);
  CHECK(us.doppler.size == us.bmode.size);
  Eigen::Matrix3d r;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) r(row, col) = X[4 * row + col] / test_options().voxel_mm;
  }
  // Orthonormal and right-handed: a rotation times the voxel size.
  CHECK((r.transpose() * r - Eigen::Matrix3d::Identity()).norm() < 1e-9);
  CHECK(r.determinant() == Approx(1.0));
  // The k axis is the probe axis, tilted against the inward craniotomy normal.
  const Eigen::Vector3d w = r.col(2), n = vec(c.truth->craniotomy().outward_normal);
  CHECK(w.dot(vec(us.probe_axis)) == Approx(1.0));
  CHECK(-w.dot(n) == Approx(std::cos(test_options().tilt_deg * M_PI / 180)).epsilon(1e-6));
  // Oblique: no axis along a RAS axis.
  for (int col = 0; col < 3; ++col) CHECK(r.col(col).cwiseAbs().maxCoeff() < 0.999);
}

TEST_CASE("B-mode is 0 outside the swept region and the footprint lies at the transducer face", "[ultrasound]") {
  const auto& us = acquisition();
  const auto& c = test::simulated_case(1);
  const Eigen::Vector3d w = vec(us.probe_axis);
  const double h = test_options().voxel_mm;
  REQUIRE(us.footprint_ras_mm.size() > 1000);
  long swept = 0;
  for (float v : us.bmode.voxels) swept += v > 0;
  CHECK(swept > 100000);
  CHECK(swept < static_cast<long>(us.bmode.voxels.size()));  // something is outside
  const auto map = c.truth->backward_map(us.bmode.size, us.bmode.X_ras_ijk);
  double face_mean = 0, deep_mean = 0;
  int checked = 0;
  for (const auto& f : us.footprint_ras_mm) {
    const Eigen::Vector3d p = vec(f);
    REQUIRE(value_at(us.bmode, p) > 0);
    REQUIRE(value_at(us.bmode, p - h * w) == 0);  // nothing above the face
    face_mean += value_at(us.bmode, p);
    deep_mean += value_at(us.bmode, p + 5 * w);
    // The face is the deformed brain surface: brain tissue 1.5 mm below it, before the
    // shift (through the backward map) ...
    const Eigen::Vector3d below = p + 1.5 * w;
    const auto ijk = index_of_ras(us.bmode.X_ras_ijk, {below.x(), below.y(), below.z()});
    const std::size_t q = us.bmode.linear_index(std::llround(ijk[0]), std::llround(ijk[1]), std::llround(ijk[2]));
    if (map.inside[q]) {
      const auto& r = map.rest_ras_mm[q];
      REQUIRE(label_at(c.anatomy.labels, {r[0], r[1], r[2]}) != phantom_labels::kBackground);
      ++checked;
    }
  }
  CHECK(checked > 0.8 * us.footprint_ras_mm.size());
  face_mean /= us.footprint_ras_mm.size();
  deep_mean /= us.footprint_ras_mm.size();
  CAPTURE(face_mean, deep_mean);
  CHECK(face_mean > 1.5 * deep_mean);  // the bright probe footprint at the face
}

TEST_CASE("US face follows the sagging brain, below its rest surface", "[ultrasound]") {
  // At the craniotomy centre the brain sank: the face point nearest the probe axis lies
  // deeper (along the inward normal) than the rest craniotomy centre.
  const auto& us = acquisition();
  const auto& c = test::simulated_case(1);
  const Eigen::Vector3d centre = vec(c.truth->craniotomy().centre_ras_mm), n = vec(c.truth->craniotomy().outward_normal);
  const Eigen::Vector3d moved = c.truth->forward(centre);
  double best = 1e9, depth = 0;
  for (const auto& f : us.footprint_ras_mm) {
    const Eigen::Vector3d d = vec(f) - moved;
    const double off_axis = (d - d.dot(n) * n).norm();
    if (off_axis < best) best = off_axis, depth = -(vec(f) - centre).dot(n);
  }
  CAPTURE(best, depth, (moved - centre).norm());
  REQUIRE(best < 1.0);
  CHECK(depth > 0.5 * (moved - centre).norm());
}

TEST_CASE("Doppler shows the deformed vessels inside the swept region, thin ones missing more often", "[ultrasound]") {
  // A power Doppler: dropout cells and the wall filter (ultrasound_simulation.h) remove
  // pieces of the tree, thin vessels (slow flow) more often than thick ones.
  const auto& us = acquisition();
  const auto& c = test::simulated_case(1);
  int in_region = 0, bright = 0, thin = 0, thin_bright = 0, thick = 0, thick_bright = 0;
  for (std::size_t n = 0; n < c.tree.points_ras_mm.size(); ++n) {
    const Eigen::Vector3d q = c.truth->forward(vec(c.tree.points_ras_mm[n]));
    if (value_at(us.bmode, q) <= 0) continue;  // outside the swept region
    const bool seen = value_at(us.doppler, q) > 60;
    ++in_region;
    bright += seen;
    if (c.tree.radii_mm[n] < 0.6) ++thin, thin_bright += seen;
    if (c.tree.radii_mm[n] >= 1.0) ++thick, thick_bright += seen;
  }
  REQUIRE(in_region > 100);
  REQUIRE(thin > 20);
  REQUIRE(thick > 20);
  const double fraction = double(bright) / in_region, thin_fraction = double(thin_bright) / thin,
               thick_fraction = double(thick_bright) / thick;
  CAPTURE(in_region, fraction, thin, thin_fraction, thick, thick_fraction);
  CHECK(fraction > 0.3);
  CHECK(fraction < 0.9);  // dropouts and the wall filter
  CHECK(thick_fraction > thin_fraction + 0.1);
  // The rest positions (undeformed tree) are not where the Doppler shows vessels: the
  // shift is visible. Count rest nodes that happen to be bright.
  int bright_at_rest = 0, rest_in_region = 0;
  for (const auto& p : c.tree.points_ras_mm) {
    if (value_at(us.bmode, vec(p)) <= 0) continue;
    ++rest_in_region;
    bright_at_rest += value_at(us.doppler, vec(p)) > 60;
  }
  CHECK(double(bright_at_rest) / std::max(1, rest_in_region) < fraction);
  // Doppler is 0 outside the swept region.
  for (std::size_t q = 0; q < us.doppler.voxels.size(); ++q) {
    if (us.bmode.voxels[q] == 0) REQUIRE(us.doppler.voxels[q] == 0);
  }
}

TEST_CASE("US simulation refuses a voxel size out of range by name", "[ultrasound]") {
  const auto& c = test::simulated_case(1);
  UltrasoundOptions o;
  o.voxel_mm = 0;
  CHECK_THROWS_WITH(simulate_ultrasound(c.anatomy, *c.truth, c.tree, o, 1), Catch::Contains("voxel_mm = 0"));
}

}  // namespace brainshift
