#include "preop/phantom/skeleton_noise.h"

#include "core/spatial_search.h"
#include "preop/phantom/seeding.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <deque>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace brainshift {

SkeletonGraph add_skeleton_noise(const SkeletonGraph& in, const SkeletonNoiseOptions& o, std::uint64_t seed,
                                 SkeletonNoiseReport* report) {
  const int n = static_cast<int>(in.points_ras_mm.size());
  if (n < 2 || !(o.perturbation_mm >= 0) || !(o.removed_percent >= 0 && o.removed_percent < 100) ||
      !(o.added_percent >= 0) || o.neighbour_levels < 0 || !(o.spur_min_distance_mm > 0) ||
      !(o.spur_max_distance_mm >= o.spur_min_distance_mm) || o.spur_min_points < 1 ||
      o.spur_max_points < o.spur_min_points || !(o.spur_step_mm > 0) || !(o.drift >= 0)) {
    throw std::invalid_argument("skeleton noise: bad input (" + std::to_string(n) + " nodes, removed " +
                                std::to_string(o.removed_percent) + " %, added " + std::to_string(o.added_percent) +
                                " %, perturbation " + std::to_string(o.perturbation_mm) + " mm)");
  }
  for (const auto& e : in.edges) {
    if (e[0] < 0 || e[1] < 0 || e[0] >= n || e[1] >= n) {
      throw std::invalid_argument("skeleton noise: edge (" + std::to_string(e[0]) + ", " + std::to_string(e[1]) +
                                  ") outside the " + std::to_string(n) + " nodes");
    }
  }
  std::mt19937_64 rng(derive_seed(seed, "skeleton-noise"));
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<std::vector<int>> neighbours(n);
  for (const auto& e : in.edges) neighbours[e[0]].push_back(e[1]), neighbours[e[1]].push_back(e[0]);

  // 1. Perturbation.
  std::vector<Eigen::Vector3d> p(n);
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) p[i][a] = in.points_ras_mm[i][a] + o.perturbation_mm * (2 * unit(rng) - 1);
  }

  // 2. Removal of a random node with its neighbours up to neighbour_levels, breadth first.
  const int target_removed = static_cast<int>(std::lround(o.removed_percent / 100.0 * n));
  std::vector<bool> removed(n, false);
  int removed_count = 0;
  std::vector<int> remaining(n);
  for (int i = 0; i < n; ++i) remaining[i] = i;
  while (removed_count < target_removed) {
    remaining.erase(std::remove_if(remaining.begin(), remaining.end(), [&](int i) { return removed[i]; }), remaining.end());
    const int start = remaining[static_cast<std::size_t>(unit(rng) * remaining.size()) % remaining.size()];
    std::deque<std::pair<int, int>> queue{{start, 0}};
    std::vector<int> seen{start};
    while (!queue.empty() && removed_count < target_removed) {
      const auto [node, level] = queue.front();
      queue.pop_front();
      if (!removed[node]) removed[node] = true, ++removed_count;
      if (level == o.neighbour_levels) continue;
      for (int m : neighbours[node]) {
        if (removed[m] || std::find(seen.begin(), seen.end(), m) != seen.end()) continue;
        seen.push_back(m);
        queue.emplace_back(m, level + 1);
      }
    }
  }
  SkeletonGraph out;
  std::vector<int> new_index(n, -1);
  for (int i = 0; i < n; ++i) {
    if (removed[i]) continue;
    new_index[i] = static_cast<int>(out.points_ras_mm.size());
    out.points_ras_mm.push_back({p[i].x(), p[i].y(), p[i].z()});
    if (!in.radii_mm.empty()) out.radii_mm.push_back(in.radii_mm[i]);
  }
  for (const auto& e : in.edges) {
    if (new_index[e[0]] >= 0 && new_index[e[1]] >= 0) out.edges.push_back({new_index[e[0]], new_index[e[1]]});
  }
  const int kept = static_cast<int>(out.points_ras_mm.size());

  // 3. Spurious vessels near the input skeleton, parallel to it, with drift (eq. 26).
  std::vector<Eigen::Vector3d> original(n);
  for (int i = 0; i < n; ++i) original[i] = {in.points_ras_mm[i][0], in.points_ras_mm[i][1], in.points_ras_mm[i][2]};
  const PointCloudIndex index(original);
  auto tangent_at = [&](int i) {
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    for (int m : neighbours[i]) {
      Eigen::Vector3d d = original[m] - original[i];
      if (t.dot(d) < 0) d = -d;
      t += d;
    }
    if (t.norm() < 1e-9) t = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    return Eigen::Vector3d(t.normalized());
  };
  const int target_added = static_cast<int>(std::lround(o.added_percent / 100.0 * kept));
  int added = 0, vessels = 0;
  for (long tries = 0; added < target_added && tries < 1000L * (target_added + 1); ++tries) {
    const int anchor = static_cast<int>(unit(rng) * n) % n;
    const Eigen::Vector3d dir = Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)).normalized();
    const double r = o.spur_min_distance_mm + unit(rng) * (o.spur_max_distance_mm - o.spur_min_distance_mm);
    const Eigen::Vector3d origin = original[anchor] + r * dir;
    double d2 = 0;
    const int closest = index.nearest(origin, &d2);
    const double d = std::sqrt(d2);
    if (d < o.spur_min_distance_mm || d > o.spur_max_distance_mm) continue;
    const int count = std::min(target_added - added,
                               o.spur_min_points + static_cast<int>(unit(rng) * (o.spur_max_points - o.spur_min_points + 1)));
    Eigen::Vector3d v = tangent_at(closest);
    if (unit(rng) < 0.5) v = -v;
    Eigen::Vector3d q = origin;
    for (int k = 0; k < count; ++k) {
      if (k > 0) {
        q += o.spur_step_mm * v;
        v = (v + o.drift * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng))).normalized();
      }
      out.points_ras_mm.push_back({q.x(), q.y(), q.z()});
      if (!in.radii_mm.empty()) out.radii_mm.push_back(o.spur_radius_mm);
      const int id = static_cast<int>(out.points_ras_mm.size()) - 1;
      if (k > 0) out.edges.push_back({id - 1, id});
    }
    added += count;
    ++vessels;
  }
  if (report) *report = {n, removed_count, added, vessels};
  return out;
}

}  // namespace brainshift
