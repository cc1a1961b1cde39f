// The elastix reference registration (GitHub issue 5): the backward-to-forward inversion on
// an analytic field, a known translation recovered through elastix with the right sign
// (the LPS/RAS convention of deformationField.nii), determinism, the temporary folder, and
// the errors (empty mask, elastix failure, missing program, bad options).
#include "intraop/elastix_reference.h"

#include <Eigen/Dense>
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <vector>
#include <string>

using namespace brainshift;
namespace fs = std::filesystem;

namespace {

// An axis-aligned grid of n^3 voxels of `spacing_mm` centred on `centre_ras`.
std::array<double, 16> centred_grid(std::int64_t n, double spacing_mm, const Eigen::Vector3d& centre_ras) {
  const double half = 0.5 * spacing_mm * static_cast<double>(n - 1);
  return {spacing_mm, 0, 0, centre_ras[0] - half, 0, spacing_mm, 0, centre_ras[1] - half,
          0, 0, spacing_mm, centre_ras[2] - half, 0, 0, 0, 1};
}

// Preop anatomy: 40 Gaussian blobs (sigma 3-5 mm, seeded) on a background of 10, so that
// every B-spline cell sees image structure (a flat region leaves an unregularized
// B-spline free to bend).
struct Blob {
  Eigen::Vector3d centre_ras;
  double sigma_mm, amplitude;
};
std::vector<Blob> make_blobs() {
  std::mt19937 rng(20170);
  std::uniform_real_distribution<double> position(-26.0, 26.0), sigma(3.0, 5.0), amplitude(40.0, 120.0);
  std::vector<Blob> blobs;
  for (int b = 0; b < 40; ++b) {
    const Eigen::Vector3d c(position(rng), position(rng), position(rng));
    const double s = sigma(rng);
    blobs.push_back({c, s, amplitude(rng)});
  }
  return blobs;
}
float anatomy(const Eigen::Vector3d& p_ras) {
  static const std::vector<Blob> blobs = make_blobs();
  double f = 10.0;
  for (const Blob& b : blobs) f += b.amplitude * std::exp(-(p_ras - b.centre_ras).squaredNorm() / (2 * b.sigma_mm * b.sigma_mm));
  return static_cast<float>(f);
}

template <typename F>
ScalarVolume sampled(std::int64_t n, double spacing_mm, const Eigen::Vector3d& centre_ras, F f) {
  ScalarVolume v = make_volume<float>({n, n, n}, centred_grid(n, spacing_mm, centre_ras));
  for (std::int64_t k = 0; k < n; ++k)
    for (std::int64_t j = 0; j < n; ++j)
      for (std::int64_t i = 0; i < n; ++i) {
        const auto p = v.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        v.at(i, j, k) = f(Eigen::Vector3d(p[0], p[1], p[2]));
      }
  return v;
}

// The brain shift of the test: preop x is at x + t intraop. Distinct signs and sizes on
// the three axes, so that a component flipped by an LPS/RAS mix-up shows.
const Eigen::Vector3d kShift_ras_mm(3.0, -2.0, 1.5);
const Eigen::Vector3d kUsCentre_ras(1.0, 0.5, -0.5);
constexpr double kSweepRadius_mm = 24.0;

// MRI: 40^3 voxels of 2 mm centred on the origin. B-mode: 36^3 voxels of 1.5 mm, the
// anatomy moved by t inside the swept ball, 0 outside it.
ScalarVolume test_mri() { return sampled(40, 2.0, Eigen::Vector3d::Zero(), anatomy); }
ScalarVolume test_bmode() {
  return sampled(36, 1.5, kUsCentre_ras, [](const Eigen::Vector3d& y) {
    return (y - kUsCentre_ras).norm() <= kSweepRadius_mm ? anatomy(y - kShift_ras_mm) : 0.0f;
  });
}

// A fresh, empty parent folder for the temporary folders of one test.
struct ScratchParent {
  fs::path path;
  explicit ScratchParent(const std::string& name)
      : path(fs::temp_directory_path() / ("brainshift_elastix_test_" + std::to_string(::getpid()) + "_" + name)) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~ScratchParent() { fs::remove_all(path); }
  bool empty() const { return fs::is_empty(path); }
};

ElastixOptions fast_options(const ScratchParent& parent) {
  ElastixOptions o;
  o.iterations = 60;
  o.samples = 2000;
  o.grid_spacing_mm = 12.0;
  o.thread_count = 2;
  o.work_parent = parent.path.string();
  return o;
}

Eigen::Vector3d at(const VectorVolume& v, std::size_t index) {
  const auto& u = v.voxels[index];
  return {u[0], u[1], u[2]};
}

}  // namespace

TEST_CASE("forward_from_backward_field inverts an affine backward map and leaves u = 0 outside the US box",
          "[elastix]") {
  // Backward map T(y) = y + d(y), d(y) = A (y - c) + b: trilinear interpolation of an
  // affine field is exact, so the only error is the fixed-point stop. T(y) = x gives
  // y = c + (I + A)^-1 (x - c - b). The iteration contracts with rate ||A|| ~ 0.08,
  // so the distance to the fixed point after the stop is below 0.08 / 0.92 * tolerance.
  const Eigen::Matrix3d A = (Eigen::Matrix3d() << 0.05, -0.02, 0.01, 0.03, -0.04, 0.02, -0.01, 0.02, 0.06).finished();
  const Eigen::Vector3d c(1, -2, 3), b(-2.5, 1.8, 3.2);
  VectorVolume d = make_volume<std::array<float, 3>>({30, 28, 26}, centred_grid(30, 1.0, Eigen::Vector3d(2, 1, 0)));
  for (std::int64_t k = 0; k < 26; ++k)
    for (std::int64_t j = 0; j < 28; ++j)
      for (std::int64_t i = 0; i < 30; ++i) {
        const auto p = d.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        const Eigen::Vector3d v = A * (Eigen::Vector3d(p[0], p[1], p[2]) - c) + b;
        d.at(i, j, k) = {static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2])};
      }
  const VoxelGrid mri_grid({24, 24, 24}, centred_grid(24, 1.7, Eigen::Vector3d(0, 0, 0)));
  const double tolerance_mm = 0.01;
  const ForwardFromBackward one = forward_from_backward_field(d, mri_grid, tolerance_mm, 30, 1);
  const ForwardFromBackward two = forward_from_backward_field(d, mri_grid, tolerance_mm, 30, 2);
  REQUIRE(one.forward_displacement_mm.voxels == two.forward_displacement_mm.voxels);

  const VoxelGrid d_grid(d);
  std::int64_t covered = 0, outside = 0;
  const Eigen::Matrix3d inverse = (Eigen::Matrix3d::Identity() + A).inverse();
  for (std::int64_t v = 0; v < mri_grid.voxel_count(); ++v) {
    const Eigen::Vector3d ijk(v % 24, (v / 24) % 24, v / (24 * 24));
    const Eigen::Vector3d x = mri_grid.ras_of_index(ijk);
    const Eigen::Vector3d u = at(one.forward_displacement_mm, static_cast<std::size_t>(v));
    const Eigen::Vector3d q = d_grid.index_of_ras(x);
    const bool inside = (q.array() >= 0).all() && q[0] <= 29 && q[1] <= 27 && q[2] <= 25;
    if (inside) {
      ++covered;
      const Eigen::Vector3d y = c + inverse * (x - c - b);
      const Eigen::Vector3d y_found = x + u;
      // A y outside the box reads d at the box boundary (constant extension): not affine there.
      const Eigen::Vector3d qy = d_grid.index_of_ras(y);
      if ((qy.array() >= 0).all() && qy[0] <= 29 && qy[1] <= 27 && qy[2] <= 25) {
        CAPTURE(v);
        // float storage of d and u: a few micrometres.
        REQUIRE((y_found - y).norm() < 0.1 * tolerance_mm + 1e-4);
      }
    } else {
      ++outside;
      REQUIRE(u.norm() == 0.0);
    }
  }
  REQUIRE(covered > 1000);  // not a vacuous pass: both cases occur
  REQUIRE(outside > 1000);
  REQUIRE(one.covered_voxel_count == covered);
  REQUIRE(one.unconverged_voxel_count == 0);
  REQUIRE(one.max_residual_mm < tolerance_mm);
}

TEST_CASE("elastix recovers a known translation with the right sign in the forward field, deterministically",
          "[elastix]") {
  const ScratchParent parent("translation");
  const ScalarVolume mri = test_mri();
  const ScalarVolume bmode = test_bmode();
  ElastixOptions options = fast_options(parent);
  const ElastixResult result = run_elastix_reference(mri, bmode, options);
  INFO(result.log_tail);
  REQUIRE(parent.empty());  // the temporary folder is gone
  REQUIRE(result.forward_displacement_mm.size == mri.size);
  REQUIRE(result.forward_displacement_mm.X_ras_ijk == mri.X_ras_ijk);
  REQUIRE(result.seconds >= result.elastix_seconds + result.transformix_seconds);

  // Inside the sweep, away from its rim by more than |t|, the forward field must be t.
  // Tolerance 1 mm (max), 0.5 mm (mean): the rigid stage alone finds t within 0.03 mm
  // here, the unregularized MI B-spline stage then bends by up to ~0.8 mm (measured
  // 0.36 mm mean, 0.81 mm max); a sign error on any axis would give >= 3 mm.
  const VoxelGrid grid(mri);
  double error_sum_mm = 0, error_max_mm = 0;
  std::int64_t checked = 0, outside = 0;
  for (std::int64_t v = 0; v < grid.voxel_count(); ++v) {
    const Eigen::Vector3d x = grid.ras_of_index(Eigen::Vector3d(v % 40, (v / 40) % 40, v / 1600));
    const Eigen::Vector3d u = at(result.forward_displacement_mm, static_cast<std::size_t>(v));
    if ((x - kUsCentre_ras).norm() < 15.0) {
      const double e = (u - kShift_ras_mm).norm();
      error_sum_mm += e;
      error_max_mm = std::max(error_max_mm, e);
      ++checked;
    }
    const Eigen::Vector3d q = VoxelGrid(bmode).index_of_ras(x);
    if (!((q.array() >= 0).all() && (q.array() <= 35).all())) {
      ++outside;
      REQUIRE(u.norm() == 0.0);  // outside the US box: u = 0
    }
  }
  REQUIRE(checked > 500);
  REQUIRE(outside > 0);
  REQUIRE(result.covered_voxel_count == grid.voxel_count() - outside);
  CAPTURE(error_sum_mm / checked, error_max_mm);
  REQUIRE(error_sum_mm / checked < 0.5);
  REQUIRE(error_max_mm < 1.0);

  // Same inputs, seed and thread count: the same field bit for bit; keep_folder keeps it all.
  options.keep_folder = true;
  const ElastixResult again = run_elastix_reference(mri, bmode, options);
  REQUIRE(again.forward_displacement_mm.voxels == result.forward_displacement_mm.voxels);
  for (const char* name : {"fixed.nii", "moving.nii", "mask.nii", "rigid.txt", "bspline.txt", "elastix.log",
                           "TransformParameters.1.txt", "deformationField.nii"}) {
    CAPTURE(name);
    REQUIRE(fs::exists(fs::path(again.folder) / name));
  }
  REQUIRE(fs::path(again.folder).parent_path() == parent.path);
}

TEST_CASE("an elastix failure names elastix, quotes its log and removes the folder", "[elastix]") {
  const ScratchParent parent("failure");
  // A B-mode far from the MRI: every sample maps outside the moving image.
  const ScalarVolume mri = test_mri();
  const ScalarVolume bmode = sampled(20, 1.5, Eigen::Vector3d(400, 0, 0), [](const Eigen::Vector3d&) { return 50.0f; });
  try {
    run_elastix_reference(mri, bmode, fast_options(parent));
    FAIL("elastix did not fail");
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    CAPTURE(message);
    REQUIRE(message.find("'elastix' failed") != std::string::npos);
    REQUIRE(message.find("outside moving image") != std::string::npos);
  }
  REQUIRE(parent.empty());
}

TEST_CASE("bad input is refused with a message naming it", "[elastix]") {
  const ScratchParent parent("input");
  const ScalarVolume mri = test_mri();
  const ScalarVolume bmode = test_bmode();
  ScalarVolume black = bmode;
  std::fill(black.voxels.begin(), black.voxels.end(), 0.0f);
  REQUIRE_THROWS_WITH(run_elastix_reference(mri, black, fast_options(parent)),
                      Catch::Contains("no voxel > 0") && Catch::Contains("mask"));

  ElastixOptions o = fast_options(parent);
  o.grid_spacing_mm = 0;
  REQUIRE_THROWS_WITH(run_elastix_reference(mri, bmode, o), Catch::Contains("grid_spacing_mm 0"));
  o = fast_options(parent);
  o.samples = 0;
  REQUIRE_THROWS_WITH(run_elastix_reference(mri, bmode, o), Catch::Contains("samples 0"));
  o = fast_options(parent);
  o.elastix_program = "/nonexistent/elastix";
  REQUIRE_THROWS_WITH(run_elastix_reference(mri, bmode, o), Catch::Contains("/nonexistent/elastix"));
  REQUIRE(parent.empty());
}
