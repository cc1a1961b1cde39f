// reconstruction_bench: times the freehand reconstruction (reconstruction/
// volume_reconstruction.h) on issue 16's size, 600 frames of 256 x 256 pixels, and prints
// the figures as JSON (no pass/fail; DESIGN.md section 3). The sweep: frames 0.1 mm apart
// (60 mm), pixels of 0.15 mm (38 mm square), each tilted by up to 3 degrees as a hand
// would, over a scene of spheres; one B-mode reconstruction (mean) and one Doppler
// (maximum) on the same grid.
//   reconstruction_bench [--frames N] [--pixels P] [--spacing-mm S]
#include "reconstruction/volume_reconstruction.h"

#include <Eigen/Dense>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

using namespace brainshift;

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 600, pixels = 256;
  double spacing_mm = 0.5;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--frames")) frames = std::stoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--pixels")) pixels = std::stoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--spacing-mm")) spacing_mm = std::stod(argv[i + 1]);
  }
  const double pixel_mm = 0.15, step_mm = 0.1;
  std::vector<TrackedFrame> sweep(static_cast<std::size_t>(frames));
  for (int f = 0; f < frames; ++f) {
    TrackedFrame& frame = sweep[static_cast<std::size_t>(f)];
    frame.columns = frame.rows = pixels;
    frame.timestamp_s = f / 30.0;
    const double tilt = 3.0 * M_PI / 180 * std::sin(0.05 * f);  // the hand's sway
    const Eigen::Vector3d u(pixel_mm, 0, 0);
    const Eigen::Vector3d v(0, pixel_mm * std::cos(tilt), pixel_mm * std::sin(tilt));
    const Eigen::Vector3d o(-0.5 * pixels * pixel_mm, -0.5 * pixels * pixel_mm * std::cos(tilt), f * step_mm);
    frame.image_to_reference_mm = {u[0], v[0], 0, o[0], u[1], v[1], 0, o[1], u[2], v[2], 1, o[2], 0, 0, 0, 1};
    frame.pixels.resize(static_cast<std::size_t>(pixels) * pixels);
    for (int r = 0; r < pixels; ++r)
      for (int c = 0; c < pixels; ++c) {
        const Eigen::Vector3d p = o + c * u + r * v;
        const double d = std::hypot(std::fmod(std::abs(p.x()), 10.0) - 5, std::fmod(std::abs(p.z()), 10.0) - 5);
        frame.pixels[static_cast<std::size_t>(r) * pixels + c] = static_cast<std::uint8_t>(d < 3 ? 200 : 40);
      }
  }
  ReconstructionOptions options;
  options.spacing_mm = spacing_mm;
  auto t = std::chrono::steady_clock::now();
  ReconstructionReport report;
  const std::vector<int> used = usable_frames(sweep, options, &report);
  const double select_s = seconds_since(t);
  t = std::chrono::steady_clock::now();
  const ScalarVolume grid = sweep_grid(sweep, used, kIdentity4, options);
  const double grid_s = seconds_since(t);
  t = std::chrono::steady_clock::now();
  const ScalarVolume bmode = reconstruct_on_grid(sweep, used, kIdentity4, grid, Compounding::kMean, options, &report);
  const double bmode_s = seconds_since(t);
  t = std::chrono::steady_clock::now();
  const ScalarVolume doppler = reconstruct_on_grid(sweep, used, kIdentity4, grid, Compounding::kMax, options);
  const double doppler_s = seconds_since(t);
  const double frame_mb = static_cast<double>(frames) * pixels * pixels / 1e6;
  const double volume_mb = static_cast<double>(grid.voxel_count()) * sizeof(float) / 1e6;
  std::printf(
      "{\"frames\": %d, \"pixels\": %d, \"spacing_mm\": %.3f, \"grid\": [%lld, %lld, %lld], \"frames_used\": %d,\n"
      " \"select_s\": %.4f, \"grid_s\": %.4f, \"bmode_mean_s\": %.4f, \"doppler_max_s\": %.4f,\n"
      " \"voxels_with_data\": %lld, \"voxels_hole_filled\": %lld, \"frames_mb\": %.1f, \"volume_mb\": %.1f,\n"
      " \"compounding_mb\": %.1f}\n",
      frames, pixels, spacing_mm, static_cast<long long>(grid.size[0]), static_cast<long long>(grid.size[1]),
      static_cast<long long>(grid.size[2]), report.frames_used, select_s, grid_s, bmode_s, doppler_s,
      static_cast<long long>(report.voxels_with_data), static_cast<long long>(report.voxels_hole_filled), frame_mb,
      volume_mb, static_cast<double>(grid.voxel_count()) * (sizeof(float) + sizeof(std::uint16_t)) / 1e6);
  return bmode.voxels.empty() || doppler.voxels.empty();
}
