// Volume reconstruction from tracked 2D frames (reconstruction/volume_reconstruction.h) on
// synthetic sweeps of analytic scenes: frames sampled from a sphere or a tube on known
// planes, reconstructed and compared with the scene; a known pose error; the skips and
// the refusals.
#include "reconstruction/volume_reconstruction.h"

#include <catch2/catch.hpp>

#include <Eigen/Dense>

#include <cmath>
#include <functional>

using namespace brainshift;

namespace {

using Scene = std::function<std::uint8_t(const Eigen::Vector3d&)>;

// A sweep along +z: frame f is the plane z = z0 + f * step_mm, its pixel (c, r) at
// (x0 + c * pixel_mm, y0 + r * pixel_mm) (ImageToReference with the pixel spacing), tilted
// about the x axis by tilt_deg; values sampled from `scene` (in the Reference frame).
std::vector<TrackedFrame> sweep(const Scene& scene, int frames, double step_mm, int pixels = 80,
                                double pixel_mm = 0.25, double tilt_deg = 0) {
  std::vector<TrackedFrame> out;
  const double x0 = -0.5 * (pixels - 1) * pixel_mm, y0 = x0, z0 = -0.5 * (frames - 1) * step_mm;
  const double t = tilt_deg * M_PI / 180;
  for (int f = 0; f < frames; ++f) {
    TrackedFrame frame;
    frame.columns = frame.rows = pixels;
    frame.timestamp_s = 0.05 * f;
    // columns along x; rows along (0, cos t, sin t); origin at (x0, y0 cos t, z_f + y0 sin t)
    frame.image_to_reference_mm = {pixel_mm, 0, 0, x0,                               //
                                   0, pixel_mm * std::cos(t), 0, y0 * std::cos(t),    //
                                   0, pixel_mm * std::sin(t), 1, z0 + f * step_mm + y0 * std::sin(t),  //
                                   0, 0, 0, 1};
    frame.pixels.resize(static_cast<std::size_t>(pixels) * pixels);
    for (int r = 0; r < pixels; ++r)
      for (int c = 0; c < pixels; ++c) {
        const Eigen::Vector3d p(x0 + c * pixel_mm, (y0 + r * pixel_mm) * std::cos(t),
                                z0 + f * step_mm + (y0 + r * pixel_mm) * std::sin(t));
        frame.pixels[static_cast<std::size_t>(r) * pixels + c] = scene(p);
      }
    out.push_back(std::move(frame));
  }
  return out;
}

Scene sphere(const Eigen::Vector3d& centre, double radius_mm) {
  return [=](const Eigen::Vector3d& p) { return static_cast<std::uint8_t>((p - centre).norm() < radius_mm ? 200 : 50); };
}

Eigen::Vector3d ras_of(const ScalarVolume& v, std::int64_t i, std::int64_t j, std::int64_t k) {
  const auto p = v.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
  return {p[0], p[1], p[2]};
}

// Centroid (RAS) and volume (mm^3) of the voxels above `threshold`.
std::pair<Eigen::Vector3d, double> bright_region(const ScalarVolume& v, float threshold, double spacing_mm) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  double count = 0;
  for (std::int64_t k = 0; k < v.size[2]; ++k)
    for (std::int64_t j = 0; j < v.size[1]; ++j)
      for (std::int64_t i = 0; i < v.size[0]; ++i)
        if (v.at(i, j, k) > threshold) {
          sum += ras_of(v, i, j, k);
          ++count;
        }
  return {sum / count, count * std::pow(spacing_mm, 3)};
}

}  // namespace

TEST_CASE("a sphere swept by parallel frames is reconstructed where it is, at its size", "[reconstruction]") {
  const Eigen::Vector3d centre(1.0, -2.0, 0.5);
  // 20 mm along z, 0.2 mm apart: the frames lie symmetrically about the 0.5 mm voxels'
  // centres (at 0.25 mm apart every other frame would tie between two voxels and go up);
  // pixels of the voxel size, whose centres are the voxel centres (sweep_grid).
  const auto frames = sweep(sphere(centre, 6.0), 101, 0.2, 40, 0.5);
  ReconstructionOptions options;
  options.spacing_mm = 0.5;
  ReconstructionReport report;
  const ScalarVolume v = reconstruct_volume(frames, kIdentity4, Compounding::kMean, options, &report);
  CHECK(report.frames_used == 101);
  CHECK(report.sweep_length_mm == Approx(20.0).epsilon(1e-9));
  CHECK(report.voxels_with_data == report.voxels);  // frames 0.2 mm apart fill every 0.5 mm voxel
  const auto [centroid, volume] = bright_region(v, 125, options.spacing_mm);
  CAPTURE(centroid.transpose(), volume);
  CHECK((centroid - centre).norm() < 0.1);
  CHECK(volume == Approx(4.0 / 3 * M_PI * std::pow(6.0, 3)).epsilon(0.05));
  // Values: inside and outside, away from the boundary.
  for (std::int64_t k = 0; k < v.size[2]; k += 3)
    for (std::int64_t j = 0; j < v.size[1]; j += 3)
      for (std::int64_t i = 0; i < v.size[0]; i += 3) {
        const double d = (ras_of(v, i, j, k) - centre).norm();
        if (d < 5) REQUIRE(v.at(i, j, k) == Approx(200));
        if (d > 7) REQUIRE(v.at(i, j, k) == Approx(50));
      }
}

TEST_CASE("the sweep's grid has i along the columns, k along the rows (row 0 at k = 0) and j across the frames",
          "[reconstruction]") {
  const auto frames = sweep(sphere(Eigen::Vector3d::Zero(), 4.0), 41, 0.25, 60, 0.25, 20.0);
  ReconstructionOptions options;
  const ScalarVolume grid = sweep_grid(frames, usable_frames(frames, options), kIdentity4, options);
  const auto axis = [&](int column) -> Eigen::Vector3d {
    return Eigen::Vector3d(grid.X_ras_ijk[column], grid.X_ras_ijk[4 + column], grid.X_ras_ijk[8 + column]) / options.spacing_mm;
  };
  const double t = 20.0 * M_PI / 180;
  const Eigen::Vector3d columns(1, 0, 0), rows(0, std::cos(t), std::sin(t));
  CHECK((axis(0) - columns).norm() < 1e-12);
  CHECK((axis(2) - rows).norm() < 1e-12);
  CHECK((axis(1) - rows.cross(columns)).norm() < 1e-12);  // right-handed: i x j = k
  CHECK(axis(0).cross(axis(1)).dot(axis(2)) == Approx(1.0));
  // Frames normal to the sweep: row 0 of each (the transducer) is within half a voxel of k = 0.
  const auto upright = sweep(sphere(Eigen::Vector3d::Zero(), 4.0), 41, 0.25, 60, 0.25, 0.0);
  const ScalarVolume upright_grid = sweep_grid(upright, usable_frames(upright, options), kIdentity4, options);
  const Eigen::Vector3d origin(upright_grid.X_ras_ijk[3], upright_grid.X_ras_ijk[7], upright_grid.X_ras_ijk[11]);
  for (const TrackedFrame& f : upright) {
    const Eigen::Vector3d row0(f.image_to_reference_mm[3], f.image_to_reference_mm[7], f.image_to_reference_mm[11]);
    REQUIRE(std::abs(row0.y() - origin.y()) <= 0.5 * options.spacing_mm + 1e-9);  // untilted rows run along y
  }
}

TEST_CASE("tilted frames of a tube: the tube axis is found within a voxel", "[reconstruction]") {
  // A tube of radius 2 mm along z through (3, 1).
  const Scene tube = [](const Eigen::Vector3d& p) {
    return static_cast<std::uint8_t>(std::hypot(p.x() - 3, p.y() - 1) < 2 ? 220 : 20);
  };
  const auto frames = sweep(tube, 101, 0.2, 80, 0.25, 20.0);
  ReconstructionOptions options;
  options.spacing_mm = 0.4;
  const ScalarVolume v = reconstruct_volume(frames, kIdentity4, Compounding::kMean, options);
  const auto [centroid, volume] = bright_region(v, 120, options.spacing_mm);
  CAPTURE(centroid.transpose());
  CHECK(std::hypot(centroid.x() - 3, centroid.y() - 1) < options.spacing_mm);
}

TEST_CASE("a known pose error shifts the reconstruction by that much, in RAS", "[reconstruction]") {
  const Eigen::Vector3d centre(0, 0, 0);
  auto frames = sweep(sphere(centre, 5.0), 61, 0.25);
  ReconstructionOptions options;
  const auto [before, v0] = bright_region(reconstruct_volume(frames, kIdentity4, Compounding::kMean, options), 125, 0.5);
  // Every pose off by (2, -1, 0.5) mm: the same pixels land 2, -1, 0.5 mm away.
  for (TrackedFrame& f : frames) {
    f.image_to_reference_mm[3] += 2;
    f.image_to_reference_mm[7] -= 1;
    f.image_to_reference_mm[11] += 0.5;
  }
  const auto [after, v1] = bright_region(reconstruct_volume(frames, kIdentity4, Compounding::kMean, options), 125, 0.5);
  CAPTURE(before.transpose(), after.transpose());
  CHECK((after - before - Eigen::Vector3d(2, -1, 0.5)).norm() < 0.05);
  // ReferenceToRas applies too: a translation of the patient registration moves it the same way.
  Matrix4Rows reference_to_ras = kIdentity4;
  reference_to_ras[3] = -2;
  reference_to_ras[7] = 1;
  reference_to_ras[11] = -0.5;
  const auto [back, v2] = bright_region(reconstruct_volume(frames, reference_to_ras, Compounding::kMean, options), 125, 0.5);
  CHECK((back - before).norm() < 0.05);
}

TEST_CASE("hole filling closes the gaps between sparse frames and not more", "[reconstruction]") {
  const auto frames = sweep(sphere({0, 0, 0}, 6.0), 21, 1.0, 40, 0.5);  // 1 mm apart, voxels and pixels of 0.5 mm
  ReconstructionOptions options;
  options.hole_fill_radius_voxels = 0;
  ReconstructionReport sparse;
  const ScalarVolume gaps = reconstruct_volume(frames, kIdentity4, Compounding::kMean, options, &sparse);
  CHECK(sparse.voxels_with_data < 0.6 * static_cast<double>(sparse.voxels));
  CHECK(sparse.voxels_hole_filled == 0);
  options.hole_fill_radius_voxels = 1;
  ReconstructionReport filled;
  const ScalarVolume v = reconstruct_volume(frames, kIdentity4, Compounding::kMean, options, &filled);
  CHECK(filled.voxels_with_data == sparse.voxels_with_data);
  CHECK(filled.voxels_with_data + filled.voxels_hole_filled == filled.voxels);
  // The filled values are the neighbours' mean: inside the sphere 200.
  const auto [centroid, volume] = bright_region(v, 125, 0.5);
  CHECK(centroid.norm() < 0.1);
  CHECK(volume == Approx(4.0 / 3 * M_PI * 216).epsilon(0.06));
  (void)gaps;
}

TEST_CASE("maximum compounding keeps the brightest frame where frames overlap", "[reconstruction]") {
  auto frames = sweep([](const Eigen::Vector3d&) { return std::uint8_t{10}; }, 20, 0.5);
  // A second pass over the same planes, brighter, as a Doppler vessel seen in one pass only.
  auto again = sweep([](const Eigen::Vector3d&) { return std::uint8_t{90}; }, 20, 0.5);
  for (std::size_t f = 0; f < again.size(); ++f) {
    again[f].timestamp_s += 10;
    frames.push_back(again[f]);
  }
  ReconstructionOptions options;
  options.hole_fill_radius_voxels = 0;
  ReconstructionReport report;
  const ScalarVolume max = reconstruct_volume(frames, kIdentity4, Compounding::kMax, options, &report);
  const ScalarVolume mean = reconstruct_volume(frames, kIdentity4, Compounding::kMean, options);
  REQUIRE(report.voxels_with_data > 0);
  for (std::size_t v = 0; v < max.voxels.size(); ++v) {
    if (max.voxels[v] == 0) continue;
    REQUIRE(max.voxels[v] == 90);
    REQUIRE(mean.voxels[v] == Approx(50));
  }
}

TEST_CASE("invalid poses, duplicates and frames out of time order are skipped and counted", "[reconstruction]") {
  auto frames = sweep(sphere({0, 0, 0}, 4.0), 30, 0.5);
  frames[3].pose_valid = false;
  frames[7].pose_valid = false;
  frames[10].timestamp_s = frames[9].timestamp_s;        // same timestamp: a duplicate
  frames[15].pixels = frames[14].pixels;                 // frozen video: same pose and pixels
  frames[15].image_to_reference_mm = frames[14].image_to_reference_mm;
  frames[20].timestamp_s = frames[18].timestamp_s - 0.01;  // before the last used one
  ReconstructionOptions options;
  ReconstructionReport report;
  const std::vector<int> used = usable_frames(frames, options, &report);
  CHECK(report.frames == 30);
  CHECK(report.skipped_invalid_pose == 2);
  CHECK(report.skipped_duplicate == 2);
  CHECK(report.skipped_out_of_order == 1);
  CHECK(report.frames_used == 25);
  CHECK(used.size() == 25);
  CHECK(std::find(used.begin(), used.end(), 20) == used.end());
}

TEST_CASE("bad sweeps are refused with the reason", "[reconstruction]") {
  ReconstructionOptions options;
  auto frames = sweep(sphere({0, 0, 0}, 4.0), 30, 0.5);
  SECTION("no valid pose") {
    for (TrackedFrame& f : frames) f.pose_valid = false;
    CHECK_THROWS_WITH(reconstruct_volume(frames, kIdentity4, Compounding::kMean, options),
                      Catch::Contains("no frame with a valid pose"));
  }
  SECTION("frames of different sizes") {
    frames[5].columns = 40;
    frames[5].pixels.resize(40 * 80);
    CHECK_THROWS_WITH(reconstruct_volume(frames, kIdentity4, Compounding::kMean, options),
                      Catch::Contains("frame 5 is 40 x 80 pixels, frame 0 80 x 80"));
  }
  SECTION("a frame whose pixels do not fill it") {
    frames[2].pixels.pop_back();
    CHECK_THROWS_WITH(reconstruct_volume(frames, kIdentity4, Compounding::kMean, options),
                      Catch::Contains("frame 2 has 6399 pixels for 80 x 80"));
  }
  SECTION("too few frames") {
    frames.resize(6);
    CHECK_THROWS_WITH(reconstruct_volume(frames, kIdentity4, Compounding::kMean, options),
                      Catch::Contains("6 usable frames") && Catch::Contains("at least 10"));
  }
  SECTION("too short a sweep") {
    options.min_sweep_length_mm = 20;
    CHECK_THROWS_WITH(reconstruct_volume(frames, kIdentity4, Compounding::kMean, options),
                      Catch::Contains("spans 14.5") && Catch::Contains("at least 20"));
  }
  SECTION("too large a grid") {
    options.spacing_mm = 0.01;
    CHECK_THROWS_WITH(reconstruct_volume(frames, kIdentity4, Compounding::kMean, options),
                      Catch::Contains("more than max_voxels"));
  }
  SECTION("out-of-range options") {
    options.spacing_mm = 0;
    CHECK_THROWS_WITH(reconstruct_volume(frames, kIdentity4, Compounding::kMean, options), Catch::Contains("spacing"));
    options.spacing_mm = 0.5;
    options.hole_fill_min_fraction = 1.5;
    CHECK_THROWS_WITH(reconstruct_volume(frames, kIdentity4, Compounding::kMean, options), Catch::Contains("fraction"));
  }
}
