#include "preop/phantom/mra_rendering.h"

#include "preop/phantom/label_numbers.h"
#include "preop/phantom/seeding.h"
#include "preop/phantom/tube_painter.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <random>

namespace brainshift {

float flow_brightness(const MraOptions& o, double radius_mm) {
  return static_cast<float>(o.vessel_min + (o.vessel_max - o.vessel_min) * std::clamp((radius_mm - 0.5) / 1.5, 0.0, 1.0));
}

ScalarVolume render_mra(const Anatomy& anatomy, const Tumor& tumor, const SkeletonGraph& tree, const MraOptions& o,
                        std::uint64_t seed) {
  const auto& labels = anatomy.labels;
  const auto size = labels.size;
  const double h = smallest_voxel_mm(labels.X_ras_ijk);
  ScalarVolume mra = make_volume<float>(size, labels.X_ras_ijk, 0.0f);

  // Background, and the city-block distance (voxel steps) outside the brain for the scalp.
  std::vector<int> steps(static_cast<std::size_t>(labels.voxel_count()), std::numeric_limits<int>::max());
  std::deque<std::int64_t> queue;
  for (std::int64_t v = 0; v < labels.voxel_count(); ++v) {
    if (labels.voxels[v] == phantom_labels::kBackground) continue;
    steps[v] = 0;
    queue.push_back(v);
    const bool csf = anatomy.t1.voxels[v] < anatomy.csf_t1_threshold;
    mra.voxels[v] = csf ? o.background_csf : o.background_brain;
  }
  const int max_steps = static_cast<int>(std::ceil(o.scalp_outer_mm / h));
  while (!queue.empty()) {
    const std::int64_t v = queue.front();
    queue.pop_front();
    if (steps[v] >= max_steps) continue;
    const std::int64_t i = v % size[0], j = (v / size[0]) % size[1], k = v / (size[0] * size[1]);
    const std::int64_t nb[6][3] = {{i - 1, j, k}, {i + 1, j, k}, {i, j - 1, k}, {i, j + 1, k}, {i, j, k - 1}, {i, j, k + 1}};
    for (const auto& n : nb) {
      if (n[0] < 0 || n[1] < 0 || n[2] < 0 || n[0] >= size[0] || n[1] >= size[1] || n[2] >= size[2]) continue;
      const std::size_t m = labels.linear_index(n[0], n[1], n[2]);
      if (steps[m] <= steps[v] + 1) continue;
      steps[m] = steps[v] + 1;
      queue.push_back(static_cast<std::int64_t>(m));
    }
  }
  for (std::int64_t v = 0; v < labels.voxel_count(); ++v) {
    const double d = steps[v] * h;
    if (steps[v] > 0 && steps[v] != std::numeric_limits<int>::max() && d >= o.scalp_inner_mm && d <= o.scalp_outer_mm) {
      mra.voxels[v] = o.scalp_value;
    }
  }

  // Bright structures by partial volume over the background (tube_painter.h).
  PartialVolumeTubes bright(size, labels.X_ras_ijk);
  // Vessels.
  for (const auto& e : tree.edges) {
    const double r = tree.radii_mm.empty() ? 0.5 : 0.5 * (tree.radii_mm[e[0]] + tree.radii_mm[e[1]]);
    bright.add(tree.points_ras_mm[e[0]], tree.points_ras_mm[e[1]], r, flow_brightness(o, r));
  }
  // Superior sagittal sinus: along the midline, 4 mm above the top brain voxel of each
  // coronal row within 2 mm of the midline.
  {
    std::vector<std::array<double, 3>> axis;
    for (std::int64_t j = 0; j < size[1]; j += std::max<std::int64_t>(1, static_cast<std::int64_t>(std::lround(3 / h)))) {
      double z_top = -std::numeric_limits<double>::infinity();
      for (std::int64_t k = 0; k < size[2]; ++k) {
        for (std::int64_t i = 0; i < size[0]; ++i) {
          const auto p = labels.ras_of_index(double(i), double(j), double(k));
          if (std::abs(p[0] - anatomy.midline_x_mm) <= 2 && labels.at(i, j, k) != phantom_labels::kBackground) {
            z_top = std::max(z_top, p[2]);
          }
        }
      }
      if (std::isfinite(z_top)) {
        const auto p = labels.ras_of_index(0, double(j), 0);
        axis.push_back({anatomy.midline_x_mm, p[1], z_top + 4});
      }
    }
    for (std::size_t n = 1; n < axis.size(); ++n) {
      if (axis[n][2] > anatomy.centre_ras_mm[2] && axis[n - 1][2] > anatomy.centre_ras_mm[2]) {
        bright.add(axis[n - 1], axis[n], 3.0, o.sinus_value);
      }
    }
  }
  // Blobs near the tumor.
  std::mt19937_64 rng(derive_seed(seed, "mra"));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int b = 0, tries = 0; b < o.blob_count && tries < 1000; ++tries) {
    std::array<double, 3> p;
    for (int a = 0; a < 3; ++a) p[a] = tumor.centre_ras_mm[a] + 40 * (2 * unit(rng) - 1);
    if (!phantom_labels::is_tissue(label_at(labels, p))) continue;
    bright.add(p, p, 1.0 + 1.5 * unit(rng), o.blob_value);
    ++b;
  }
  bright.blend_into(mra);
  std::normal_distribution<double> gauss(0.0, o.noise_sd);
  for (std::int64_t v = 0; v < labels.voxel_count(); ++v) {
    float& m = mra.voxels[v];
    if (m > 0) m = static_cast<float>(std::max(0.0, m + gauss(rng)));
  }
  return mra;
}

}  // namespace brainshift
