// Timings of the vessel and footprint extraction on volumes of realistic size: skeletonize
// on an MRA-sized mask, extract_mra_vessels on a 1 mm MRA cropped to ~80^3, and the
// intraoperative pair extract_doppler_vessels + extract_probe_footprint on 0.4 mm US
// volumes of 200 x 200 x 150 voxels. Prints figures (median of `repeats` runs, default 3);
// no pass/fail. Usage: imaging_bench [repeats]
#include "core/point_decimation.h"
#include "imaging/doppler_vessels.h"
#include "imaging/mra_vessels.h"
#include "imaging/probe_footprint.h"
#include "imaging/vessel_skeleton.h"
#include "tests/imaging/synthetic_vessels.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <vector>

using namespace brainshift;
using namespace brainshift::testing;

namespace {

double median_seconds(int repeats, const std::function<void()>& run) {
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    run();
    t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

// Three copies of the reference tree, scaled up, spread across the field.
TubeTree forest(const std::array<double, 3>& centre, double scale) {
  TubeTree all;
  const std::array<std::array<double, 3>, 3> offsets{{{-14, -10, 0}, {12, 8, 4}, {0, 14, -8}}};
  for (const auto& o : offsets) {
    const TubeTree t = reference_tree({centre[0] + o[0], centre[1] + o[1], centre[2] + o[2]}, scale);
    all.segments.insert(all.segments.end(), t.segments.begin(), t.segments.end());
  }
  return all;
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 3;
  std::printf("imaging_bench: median of %d runs\n", repeats);

  {  // skeletonize on an 80^3, 1 mm mask
    const std::array<std::int64_t, 3> size{80, 80, 80};
    const auto X = grid_matrix(size, {1, 1, 1}, {0, 0, 0}, {1, 2, 3}, 20);
    const auto mask = render_mask(forest({0, 0, 0}, 1.2), size, X);
    std::int64_t vessel = 0;
    for (auto m : mask.voxels) vessel += m;
    SkeletonResult r;
    const double t = median_seconds(repeats, [&] { r = skeletonize(mask); });
    std::printf("skeletonize   80x80x80 @ 1 mm, %lld vessel voxels: %.3f s (%zu points, %d branches, %d junctions)\n",
                static_cast<long long>(vessel), t, r.graph.points_ras_mm.size(), r.branches, r.junctions);
  }
  {  // MRA: 1 mm volume 160 x 160 x 120, crop 80^3
    const std::array<std::int64_t, 3> size{160, 160, 120};
    const auto X = grid_matrix(size, {1, 1, 1}, {0, 0, 0}, {0, 0, 1}, 0);
    const TubeTree tree = forest({0, 0, 0}, 1.2);
    const ScalarVolume mra = render_mra(tree, {}, {{0, 0, -20}, 70, {-25, 25, 25}, 5}, size, X, 3u);
    MraExtractionOptions o;
    o.crop_centre_ras_mm = {0, 0, 0};
    o.crop_half_extent_mm = {40, 40, 40};
    MraExtractionReport report;
    SkeletonGraph g;
    const double t = median_seconds(repeats, [&] { g = extract_mra_vessels(mra, o, &report); });
    std::printf("MRA vessels   160x160x120 @ 1 mm, crop 80^3: %.3f s (threshold %.1f, %lld mask voxels, %zu points, %d branches)\n",
                t, report.threshold, static_cast<long long>(report.mask_voxels), g.points_ras_mm.size(), report.branches);
  }
  {  // intraop: Doppler and B-mode, 200 x 200 x 150 @ 0.4 mm
    const std::array<std::int64_t, 3> size{200, 200, 150};
    const auto X = grid_matrix(size, {0.4, 0.4, 0.4}, {0, 0, 0}, {0.3, 1, 0.2}, 15);
    const ScalarVolume doppler = render_doppler(forest({0, 0, -4}, 1.0), size, X, {0, 0, 28}, 5u);
    const ScalarVolume bmode = render_bmode(tilted_probe({0, 0, 27}), 20, 15, 50, size, X, 6u);
    DopplerExtractionReport dr;
    SkeletonGraph vessels;
    FootprintResult footprint;
    const double td = median_seconds(repeats, [&] { vessels = extract_doppler_vessels(doppler, {}, &dr); });
    const double tf = median_seconds(repeats, [&] { footprint = extract_probe_footprint(bmode); });
    const double tdec = median_seconds(repeats, [&] {
      decimate_skeleton(vessels, 2.5);
      decimate_points(footprint.points_ras_mm, 10.0);
    });
    std::printf("Doppler       200x200x150 @ 0.4 mm: %.3f s (threshold %.1f, %lld mask voxels, %zu points, %d branches, %d junctions)\n",
                td, dr.threshold, static_cast<long long>(dr.mask_voxels), vessels.points_ras_mm.size(), dr.branches, dr.junctions);
    std::printf("footprint     200x200x150 @ 0.4 mm: %.3f s (threshold %.1f, %lld boundary voxels, %zu points)\n", tf,
                footprint.threshold, static_cast<long long>(footprint.boundary_voxels), footprint.points_ras_mm.size());
    std::printf("decimation    2.5 mm / 10 mm: %.4f s (%zu vessel points, %zu footprint points)\n", tdec,
                decimate_skeleton(vessels, 2.5).points_ras_mm.size(), decimate_points(footprint.points_ras_mm, 10.0).size());
    std::printf("intraop total (Doppler + footprint + decimation): %.3f s\n", td + tf + tdec);
  }
  return 0;
}
