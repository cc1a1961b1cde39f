#include "imaging/sweep_edge.h"

#include "imaging/image_grid.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace brainshift {

std::vector<SweepEdgeSample> sweep_edge_near(const ScalarVolume& bmode,
                                             const std::vector<std::array<double, 3>>& points_ras_mm,
                                             double search_radius_mm) {
  const ImageGrid grid(bmode, "B-mode volume");
  if (!(search_radius_mm > 0 && search_radius_mm <= 20)) {
    std::ostringstream s;
    s << "sweep edge: search radius " << search_radius_mm << " mm (need one in (0, 20])";
    throw std::invalid_argument(s.str());
  }
  const double s = grid.min_spacing_mm();
  int half[3];
  for (int c = 0; c < 3; ++c) half[c] = static_cast<int>(std::ceil(search_radius_mm / grid.spacing_mm()[c])) + 1;
  // Outside the sweep: the voxels <= 0 that connect (6-neighbours) to the grid's faces; a
  // pocket of voxels <= 0 enclosed by the sweep (an anechoic cavity) is inside it.
  std::vector<std::uint8_t> outside_voxel(static_cast<std::size_t>(grid.voxel_count()), 0);
  std::vector<std::int64_t> queue;
  const auto& size = grid.size();
  auto reach = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    const std::int64_t v = grid.linear(i, j, k);
    if (outside_voxel[static_cast<std::size_t>(v)] || bmode.voxels[static_cast<std::size_t>(v)] > 0) return;
    outside_voxel[static_cast<std::size_t>(v)] = 1;
    queue.push_back(v);
  };
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i)
        if (i == 0 || j == 0 || k == 0 || i == size[0] - 1 || j == size[1] - 1 || k == size[2] - 1) reach(i, j, k);
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const auto [i, j, k] = grid.ijk(queue[q]);
    if (i > 0) reach(i - 1, j, k);
    if (i + 1 < size[0]) reach(i + 1, j, k);
    if (j > 0) reach(i, j - 1, k);
    if (j + 1 < size[1]) reach(i, j + 1, k);
    if (k > 0) reach(i, j, k - 1);
    if (k + 1 < size[2]) reach(i, j, k + 1);
  }

  std::vector<SweepEdgeSample> samples(points_ras_mm.size());
  std::vector<std::pair<double, std::array<double, 3>>> outside;  // (distance, centre)
  for (std::size_t n = 0; n < points_ras_mm.size(); ++n) {
    const std::array<double, 3>& p = points_ras_mm[n];
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      std::ostringstream m;
      m << "sweep edge: point " << n << " is not finite";
      throw std::invalid_argument(m.str());
    }
    const std::array<double, 3> index = grid.continuous_index(p);
    std::int64_t at[3];
    for (int c = 0; c < 3; ++c) at[c] = std::llround(index[c]);
    outside.clear();
    double nearest = std::numeric_limits<double>::infinity();
    for (std::int64_t k = at[2] - half[2]; k <= at[2] + half[2]; ++k)
      for (std::int64_t j = at[1] - half[1]; j <= at[1] + half[1]; ++j)
        for (std::int64_t i = at[0] - half[0]; i <= at[0] + half[0]; ++i) {
          if (grid.contains(i, j, k) && !outside_voxel[static_cast<std::size_t>(grid.linear(i, j, k))]) continue;
          const std::array<double, 3> o =  // the voxel's centre, inside the grid or beyond it
              bmode.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
          const double d = distance_mm(o, p);
          if (d > search_radius_mm) continue;
          outside.push_back({d, o});
          nearest = std::min(nearest, d);
        }
    SweepEdgeSample& sample = samples[n];
    if (outside.empty()) {
      sample.distance_mm = std::numeric_limits<double>::infinity();
      continue;
    }
    sample.distance_mm = std::max(nearest - 0.5 * s, 0.0);
    std::array<double, 3> mean{0, 0, 0};
    int count = 0;
    for (const auto& [d, o] : outside) {
      if (d > nearest + s) continue;
      for (int c = 0; c < 3; ++c) mean[c] += o[c];
      ++count;
    }
    std::array<double, 3> inward;
    for (int c = 0; c < 3; ++c) inward[c] = p[c] - mean[c] / count;
    const double length = std::sqrt(inward[0] * inward[0] + inward[1] * inward[1] + inward[2] * inward[2]);
    if (length > 0)
      for (int c = 0; c < 3; ++c) sample.inward_ras[c] = inward[c] / length;
  }
  return samples;
}

}  // namespace brainshift
