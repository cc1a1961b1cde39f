// Benchmark of the image update (§6.3) at the size of the Colin27 MRI (181 x 217 x 181,
// 1 mm) with a procedural hemi-ellipsoid brain of ~10k nodes / ~60k tets deformed by
// the synthetic scene's craniotomy sag (6 mm). Prints the best of 5 runs per step for
// 1 and 2 threads; no pass/fail (DESIGN.md §3, §8: 44 ms for rasterization + warp of a
// 4 mm Colin27 mesh on 2 threads).
#include "core/procedural_mesh.h"
#include "core/synthetic_scene.h"
#include "intraop/image_update.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <functional>
#include <string>

using namespace brainshift;

namespace {

constexpr int kRepeats = 5;

struct Timing {
  double wall_ms = 1e300;  // best wall-clock time of the repeats
  double cpu_ms = 1e300;   // best process CPU time (all threads): the work, whatever the machine's load
};

double cpu_now_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

Timing best_of(int repeats, const std::function<void()>& step) {
  Timing best;
  for (int r = 0; r < repeats; ++r) {
    const double cpu0 = cpu_now_ms();
    const auto t0 = std::chrono::steady_clock::now();
    step();
    best.wall_ms = std::min(best.wall_ms,
                            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    best.cpu_ms = std::min(best.cpu_ms, cpu_now_ms() - cpu0);
  }
  return best;
}

}  // namespace

int main() {
  const Eigen::Vector3d radii_mm(70, 85, 60);
  const double spacing_mm = 4.2;
  const TetMesh mesh = make_hemi_ellipsoid_mesh(radii_mm, spacing_mm);
  const Eigen::Vector3d craniotomy_mm(35, 0, 50);
  const double sag_mm = 6.0;
  Positions deformed = mesh.rest_positions_mm;
  for (int n = 0; n < mesh.node_count(); ++n) {
    deformed.row(n) += synthetic_sag_mm(mesh.rest_positions_mm.row(n).transpose(), craniotomy_mm, sag_mm).transpose();
  }

  // The MNI/Colin27 grid: 1 mm, RAS-aligned, the brain (x >= 0 half) well inside.
  const std::array<std::int64_t, 3> size{181, 217, 181};
  const std::array<double, 16> X_ras_ijk{1, 0, 0, -90, 0, 1, 0, -126, 0, 0, 1, -72, 0, 0, 0, 1};
  const VoxelGrid grid(size, X_ras_ijk);
  ScalarVolume mri = make_volume<float>(size, X_ras_ijk);
  LabelVolume labels = make_volume<std::uint16_t>(size, X_ras_ijk);
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const auto p = mri.ras_of_index(double(i), double(j), double(k));
        mri.at(i, j, k) = static_cast<float>(100 + 20 * std::sin(p[0] / 9) * std::cos(p[1] / 7) + p[2]);
        labels.at(i, j, k) = static_cast<std::uint16_t>((i / 8 + j / 8 + k / 8) % 4);
      }

  std::printf(
      "image update benchmark: grid %lld x %lld x %lld (%.1f M voxels), mesh %d nodes, %d tets (%.1f mm), "
      "sag %.1f mm\n",
      static_cast<long long>(size[0]), static_cast<long long>(size[1]), static_cast<long long>(size[2]),
      grid.voxel_count() / 1e6, mesh.node_count(), mesh.tet_count(), spacing_mm, sag_mm);
  // The machine is shared: the load says how far the figures are from an idle machine.
  std::string load;
  std::getline(std::ifstream("/proc/loadavg"), load);
  std::printf("load average (1, 5, 15 min, running/total): %s; best of %d runs per step\n", load.c_str(), kRepeats);
  for (int threads : {1, 2}) {
    const ImageUpdateOptions options{.thread_count = threads};
    ForwardDisplacementField field;
    BackwardMap map;
    ScalarVolume warped;
    LabelVolume warped_labels;
    const Timing forward =
        best_of(kRepeats, [&] { field = forward_displacement_field(mesh, deformed, grid, options); });
    const Timing backward = best_of(kRepeats, [&] { map = backward_map(mesh, deformed, grid, options); });
    const Timing warp = best_of(kRepeats, [&] { warped = warp_scalar(mri, map, 0.0f, options); });
    const Timing warp_l = best_of(kRepeats, [&] { warped_labels = warp_labels(labels, map, 0, options); });
    std::printf(
        "threads %d (wall ms / cpu ms): forward field %.1f / %.1f (%lld voxels inside), backward map %.1f / %.1f "
        "(%lld mapped, %lld vacated), warp_scalar %.1f / %.1f, warp_labels %.1f / %.1f; "
        "field + map + warp %.1f / %.1f\n",
        threads, forward.wall_ms, forward.cpu_ms, static_cast<long long>(field.inside_count), backward.wall_ms,
        backward.cpu_ms, static_cast<long long>(map.mapped_count), static_cast<long long>(map.vacated_count),
        warp.wall_ms, warp.cpu_ms, warp_l.wall_ms, warp_l.cpu_ms, forward.wall_ms + backward.wall_ms + warp.wall_ms,
        forward.cpu_ms + backward.cpu_ms + warp.cpu_ms);
  }
  return 0;
}
