#include "preop/tet_splits.h"

#include "core/mesh_quality.h"
#include "preop/tet_stars.h"

#include <algorithm>
#include <array>
#include <optional>
#include <tuple>
#include <utility>

namespace brainshift {
namespace {

using Corners = std::array<Eigen::Vector3d, 4>;

struct Split {
  Eigen::Vector3d point;
  double min_dihedral_deg = 0;  // of the four tets it makes
};

// The grid point of the header whose four tets have the largest smallest dihedral angle,
// among those meeting both bounds. An interior point keeps every new tet oriented as the
// split one.
std::optional<Split> best_split(const Corners& x, double min_dihedral, double min_ratio) {
  std::optional<Split> best;
  for (int k0 = 1; k0 <= 7; ++k0)
    for (int k1 = 1; k1 <= 7; ++k1)
      for (int k2 = 1; k2 <= 7; ++k2)
        for (int k3 = 1; k3 <= 7; ++k3) {
          const Eigen::Vector3d p = (k0 * x[0] + k1 * x[1] + k2 * x[2] + k3 * x[3]) / (k0 + k1 + k2 + k3);
          double angle = 180, ratio = 1;
          for (int c = 0; c < 4; ++c) {
            Corners made = x;
            made[c] = p;
            angle = std::min(angle, min_dihedral_deg(made));
            ratio = std::min(ratio, radius_ratio(made));
          }
          if (angle >= min_dihedral && ratio >= min_ratio && (!best || angle > best->min_dihedral_deg)) {
            best = Split{p, angle};
          }
        }
  return best;
}

}  // namespace

SplitReport split_for_thin_boundary_nodes(TetMesh& mesh, std::vector<std::uint8_t>& subdomains,
                                          const SplitOptions& options) {
  const int nodes = mesh.node_count(), tets = mesh.tet_count();
  const std::vector<bool> boundary = boundary_nodes(mesh);
  const std::vector<std::vector<int>> stars = node_tets(mesh);
  std::vector<int> count(static_cast<std::size_t>(nodes));
  for (int n = 0; n < nodes; ++n) {
    count[static_cast<std::size_t>(n)] = static_cast<int>(stars[static_cast<std::size_t>(n)].size());
  }

  const auto corners = [&](int t) {
    Corners x;
    for (int c = 0; c < 4; ++c) x[c] = mesh.rest_positions_mm.row(mesh.tets(t, c)).transpose();
    return x;
  };
  std::vector<bool> split(static_cast<std::size_t>(tets), false);
  // The best split among node v's tets not split yet and holding no ear, with radius ratios
  // down to min(bound, the tet's); the tet, or -1.
  const auto best_split_at = [&](int v, double bound) {
    std::pair<std::optional<Split>, int> best{std::nullopt, -1};
    for (int t : stars[static_cast<std::size_t>(v)]) {
      bool holds_ear = false;
      for (int c = 0; c < 4; ++c) {
        const auto n = static_cast<std::size_t>(mesh.tets(t, c));
        holds_ear = holds_ear || (boundary[n] && count[n] < options.min_node_tets);
      }
      if (split[static_cast<std::size_t>(t)] || holds_ear) continue;
      const Corners x = corners(t);
      const auto s = best_split(x, options.min_dihedral_deg, std::min(bound, radius_ratio(x)));
      if (s && (!best.first || s->min_dihedral_deg > best.first->min_dihedral_deg)) best = {s, t};
    }
    return best;
  };
  std::vector<Eigen::Vector3d> new_points;
  std::vector<std::array<int, 4>> new_tets;
  std::vector<int> new_tet_source;  // the split tet whose attributes a new tet takes
  SplitReport report;
  for (int v = 0; v < nodes; ++v) {
    const int degree = count[static_cast<std::size_t>(v)];
    const bool thin = degree >= options.min_node_tets && degree < options.min_boundary_node_tets;
    if (!boundary[static_cast<std::size_t>(v)] || !thin) continue;
    auto [best, best_tet] = best_split_at(v, options.min_radius_ratio);
    if (!best) std::tie(best, best_tet) = best_split_at(v, options.fallback_radius_ratio);
    if (!best) continue;
    const int p = nodes + static_cast<int>(new_points.size());
    new_points.push_back(best->point);
    const std::array<int, 4> old = {mesh.tets(best_tet, 0), mesh.tets(best_tet, 1), mesh.tets(best_tet, 2),
                                    mesh.tets(best_tet, 3)};
    for (int c = 1; c < 4; ++c) {
      std::array<int, 4> made = old;
      made[static_cast<std::size_t>(c)] = p;
      new_tets.push_back(made);
      new_tet_source.push_back(best_tet);
    }
    mesh.tets(best_tet, 0) = p;  // the split tet's row becomes (p, b, c, d)
    split[static_cast<std::size_t>(best_tet)] = true;
    for (int n : old) count[static_cast<std::size_t>(n)] += 2;
    ++report.splits;
  }

  mesh.rest_positions_mm.conservativeResize(nodes + static_cast<Eigen::Index>(new_points.size()), 3);
  for (std::size_t i = 0; i < new_points.size(); ++i)
    mesh.rest_positions_mm.row(nodes + static_cast<Eigen::Index>(i)) = new_points[i].transpose();
  mesh.tets.conservativeResize(tets + static_cast<Eigen::Index>(new_tets.size()), 4);
  for (std::size_t i = 0; i < new_tets.size(); ++i) {
    const auto row = tets + static_cast<Eigen::Index>(i);
    for (int c = 0; c < 4; ++c) mesh.tets(row, c) = new_tets[i][static_cast<std::size_t>(c)];
    const auto source = static_cast<std::size_t>(new_tet_source[i]);
    subdomains.push_back(subdomains[source]);
    if (!mesh.labels.empty()) mesh.labels.push_back(mesh.labels[source]);
    if (!mesh.materials.empty()) mesh.materials.push_back(mesh.materials[source]);
  }
  return report;
}

}  // namespace brainshift
