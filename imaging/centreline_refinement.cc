#include "imaging/centreline_refinement.h"

#include "imaging/image_grid.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace brainshift {

namespace {

using Vec = std::array<double, 3>;

Vec minus(const Vec& a, const Vec& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// The branch direction at a point of degree 1 or 2, unit; {0, 0, 0} when it has none.
Vec tangent(const SkeletonGraph& s, const std::vector<std::vector<int>>& neighbours, int p) {
  const std::vector<int>& n = neighbours[p];
  if (n.empty() || n.size() > 2) return {0, 0, 0};
  const Vec d = n.size() == 2 ? minus(s.points_ras_mm[n[1]], s.points_ras_mm[n[0]])
                              : minus(s.points_ras_mm[n[0]], s.points_ras_mm[p]);
  const double length = std::sqrt(dot(d, d));
  if (!(length > 0)) return {0, 0, 0};
  return {d[0] / length, d[1] / length, d[2] / length};
}

}  // namespace

std::optional<CentrelineRefinementParameters> centreline_refinement_of_radius(double radius_mm) {
  if (!(radius_mm > 0)) return std::nullopt;
  CentrelineRefinementParameters parameters;
  parameters.radius_mm = radius_mm;
  return parameters;
}

void refine_centreline(SkeletonGraph& skeleton, const ScalarVolume& intensity,
                       const CentrelineRefinementParameters& parameters, CentrelineRefinementReport* report) {
  if (!(parameters.radius_mm > 0) || !(parameters.slab_mm > 0) || !std::isfinite(parameters.radius_mm) ||
      !std::isfinite(parameters.slab_mm)) {
    throw std::invalid_argument("centreline refinement: radius_mm = " + std::to_string(parameters.radius_mm) +
                                ", slab_mm = " + std::to_string(parameters.slab_mm) + " (need both > 0)");
  }
  const ImageGrid grid(intensity, "centreline refinement volume");
  const int points = static_cast<int>(skeleton.points_ras_mm.size());
  std::vector<std::vector<int>> neighbours(points);
  for (const auto& [a, b] : skeleton.edges) {
    if (a < 0 || b < 0 || a >= points || b >= points)
      throw std::invalid_argument("centreline refinement: edge [" + std::to_string(a) + ", " + std::to_string(b) +
                                  "] outside the " + std::to_string(points) + " points");
    neighbours[a].push_back(b);
    neighbours[b].push_back(a);
  }
  int half[3];
  for (int c = 0; c < 3; ++c) half[c] = static_cast<int>(std::ceil(parameters.radius_mm / grid.spacing_mm()[c]));

  std::vector<Vec> refined = skeleton.points_ras_mm;
  std::vector<float> cube;
  CentrelineRefinementReport r;
  for (int p = 0; p < points; ++p) {
    const Vec t = tangent(skeleton, neighbours, p);
    if (dot(t, t) == 0) continue;
    const Vec& x = skeleton.points_ras_mm[p];
    const Vec index = grid.continuous_index(x);
    std::int64_t centre[3];
    for (int c = 0; c < 3; ++c) centre[c] = std::llround(index[c]);
    cube.clear();
    for (std::int64_t k = centre[2] - half[2]; k <= centre[2] + half[2]; ++k)
      for (std::int64_t j = centre[1] - half[1]; j <= centre[1] + half[1]; ++j)
        for (std::int64_t i = centre[0] - half[0]; i <= centre[0] + half[0]; ++i)
          if (grid.contains(i, j, k)) cube.push_back(intensity.at(i, j, k));
    if (cube.empty()) continue;
    auto middle = cube.begin() + static_cast<std::ptrdiff_t>(cube.size() / 2);
    std::nth_element(cube.begin(), middle, cube.end());
    const double background = *middle;
    double weight = 0;
    Vec shift{0, 0, 0};
    for (std::int64_t k = centre[2] - half[2]; k <= centre[2] + half[2]; ++k)
      for (std::int64_t j = centre[1] - half[1]; j <= centre[1] + half[1]; ++j)
        for (std::int64_t i = centre[0] - half[0]; i <= centre[0] + half[0]; ++i) {
          if (!grid.contains(i, j, k)) continue;
          const double w = intensity.at(i, j, k) - background;
          if (!(w > 0)) continue;
          const Vec d = minus(grid.ras(grid.linear(i, j, k)), x);
          const double along = dot(d, t);
          const Vec perp{d[0] - along * t[0], d[1] - along * t[1], d[2] - along * t[2]};
          if (std::abs(along) > parameters.slab_mm || dot(perp, perp) > parameters.radius_mm * parameters.radius_mm)
            continue;
          weight += w;
          for (int c = 0; c < 3; ++c) shift[c] += w * perp[c];
        }
    if (!(weight > 0)) continue;
    for (int c = 0; c < 3; ++c) refined[p][c] = x[c] + shift[c] / weight;
    ++r.moved;
    r.mean_move_mm += std::sqrt(dot(shift, shift)) / weight;
  }
  if (r.moved > 0) r.mean_move_mm /= r.moved;
  skeleton.points_ras_mm = std::move(refined);
  if (report) *report = r;
}

}  // namespace brainshift
