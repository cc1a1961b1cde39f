#include "core/point_decimation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <sstream>
#include <stdexcept>
#include <unordered_map>

namespace brainshift {
namespace {

void check_points(const std::vector<std::array<double, 3>>& points, double spacing_mm, const char* what) {
  std::ostringstream problem;
  if (!(spacing_mm > 0) || !std::isfinite(spacing_mm)) problem << "spacing_mm = " << spacing_mm << " (need > 0); ";
  for (std::size_t p = 0; p < points.size(); ++p)
    if (!std::isfinite(points[p][0]) || !std::isfinite(points[p][1]) || !std::isfinite(points[p][2])) {
      problem << "point " << p << " is not finite; ";
      break;
    }
  if (!problem.str().empty()) throw std::invalid_argument(std::string(what) + ": " + problem.str());
}

// Kept points bucketed by cells of size spacing: a point closer than spacing to p lies in
// one of the 27 cells around p's cell.
class DiscGrid {
 public:
  DiscGrid(const std::vector<std::array<double, 3>>& points, double spacing_mm)
      : points_(points), spacing_(spacing_mm) {}

  bool free_at(int p) const {
    const auto c = cell(points_[static_cast<std::size_t>(p)]);
    for (std::int64_t dz = -1; dz <= 1; ++dz)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dx = -1; dx <= 1; ++dx) {
          const auto it = cells_.find(key({c[0] + dx, c[1] + dy, c[2] + dz}));
          if (it == cells_.end()) continue;
          for (int q : it->second)
            if (squared_distance(p, q) < spacing_ * spacing_) return false;
        }
    return true;
  }
  void keep(int p) { cells_[key(cell(points_[static_cast<std::size_t>(p)]))].push_back(p); }

 private:
  std::array<std::int64_t, 3> cell(const std::array<double, 3>& x) const {
    return {static_cast<std::int64_t>(std::floor(x[0] / spacing_)), static_cast<std::int64_t>(std::floor(x[1] / spacing_)),
            static_cast<std::int64_t>(std::floor(x[2] / spacing_))};
  }
  static std::uint64_t key(const std::array<std::int64_t, 3>& c) {
    // 21 bits per axis (cells within +-1e6 of the origin); collisions only cost time.
    auto bits = [](std::int64_t v) { return static_cast<std::uint64_t>(v) & 0x1fffffu; };
    return bits(c[0]) | bits(c[1]) << 21 | bits(c[2]) << 42;
  }
  double squared_distance(int a, int b) const {
    const auto& x = points_[static_cast<std::size_t>(a)];
    const auto& y = points_[static_cast<std::size_t>(b)];
    return (x[0] - y[0]) * (x[0] - y[0]) + (x[1] - y[1]) * (x[1] - y[1]) + (x[2] - y[2]) * (x[2] - y[2]);
  }
  const std::vector<std::array<double, 3>>& points_;
  double spacing_;
  std::unordered_map<std::uint64_t, std::vector<int>> cells_;
};

}  // namespace

std::vector<int> decimate_points(const std::vector<std::array<double, 3>>& points_mm, double spacing_mm) {
  check_points(points_mm, spacing_mm, "decimate_points");
  DiscGrid grid(points_mm, spacing_mm);
  std::vector<int> kept;
  for (int p = 0; p < static_cast<int>(points_mm.size()); ++p)
    if (grid.free_at(p)) {
      grid.keep(p);
      kept.push_back(p);
    }
  return kept;
}

SkeletonGraph decimate_skeleton(const SkeletonGraph& graph, double spacing_mm) {
  check_points(graph.points_ras_mm, spacing_mm, "decimate_skeleton");
  const int P = static_cast<int>(graph.points_ras_mm.size());
  if (!graph.radii_mm.empty() && graph.radii_mm.size() != graph.points_ras_mm.size()) {
    std::ostringstream s;
    s << "decimate_skeleton: " << graph.radii_mm.size() << " radii for " << P << " points";
    throw std::invalid_argument(s.str());
  }
  std::vector<std::vector<int>> adjacent(static_cast<std::size_t>(P));
  for (std::size_t e = 0; e < graph.edges.size(); ++e) {
    const auto [a, b] = graph.edges[e];
    if (a < 0 || b < 0 || a >= P || b >= P) {
      std::ostringstream s;
      s << "decimate_skeleton: edge " << e << " (" << a << ", " << b << ") out of range [0, " << P << ")";
      throw std::invalid_argument(s.str());
    }
    if (a == b) continue;
    adjacent[static_cast<std::size_t>(a)].push_back(b);
    adjacent[static_cast<std::size_t>(b)].push_back(a);
  }
  auto degree = [&](int p) { return adjacent[static_cast<std::size_t>(p)].size(); };

  DiscGrid grid(graph.points_ras_mm, spacing_mm);
  std::vector<int> new_index(static_cast<std::size_t>(P), -1);
  SkeletonGraph out;
  auto keep = [&](int p) {
    grid.keep(p);
    new_index[static_cast<std::size_t>(p)] = static_cast<int>(out.points_ras_mm.size());
    out.points_ras_mm.push_back(graph.points_ras_mm[static_cast<std::size_t>(p)]);
    if (!graph.radii_mm.empty()) out.radii_mm.push_back(graph.radii_mm[static_cast<std::size_t>(p)]);
  };
  std::vector<bool> is_node(static_cast<std::size_t>(P), false);
  for (int p = 0; p < P; ++p)
    if (degree(p) != 2) {
      is_node[static_cast<std::size_t>(p)] = true;
      keep(p);
    }

  std::set<std::array<int, 2>> edges;
  auto add_edge = [&](int a, int b) {
    if (a != b) edges.insert({std::min(a, b), std::max(a, b)});
  };
  std::vector<bool> visited(static_cast<std::size_t>(P), false);  // degree-2 points walked
  // Walks the branch leaving `start` (a kept node) through its neighbour `next`.
  auto walk = [&](int start, int next) {
    int previous = start, current = next, last_kept = new_index[static_cast<std::size_t>(start)];
    while (!is_node[static_cast<std::size_t>(current)] && !visited[static_cast<std::size_t>(current)]) {
      visited[static_cast<std::size_t>(current)] = true;
      if (grid.free_at(current)) {
        keep(current);
        add_edge(last_kept, new_index[static_cast<std::size_t>(current)]);
        last_kept = new_index[static_cast<std::size_t>(current)];
      }
      const auto& n = adjacent[static_cast<std::size_t>(current)];
      const int following = n[0] == previous ? n[1] : n[0];
      previous = current;
      current = following;
    }
    if (is_node[static_cast<std::size_t>(current)]) add_edge(last_kept, new_index[static_cast<std::size_t>(current)]);
  };
  for (int p = 0; p < P; ++p)
    if (is_node[static_cast<std::size_t>(p)])
      for (int q : adjacent[static_cast<std::size_t>(p)])
        if (is_node[static_cast<std::size_t>(q)] || !visited[static_cast<std::size_t>(q)]) walk(p, q);
  // Closed loops of degree-2 points: their first point becomes a node.
  for (int p = 0; p < P; ++p)
    if (!is_node[static_cast<std::size_t>(p)] && !visited[static_cast<std::size_t>(p)]) {
      is_node[static_cast<std::size_t>(p)] = true;
      keep(p);
      walk(p, adjacent[static_cast<std::size_t>(p)][0]);
    }
  out.edges.assign(edges.begin(), edges.end());
  return out;
}

}  // namespace brainshift
