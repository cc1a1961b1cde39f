#include "imaging/vessel_skeleton.h"

#include "imaging/distance_map.h"
#include "imaging/image_grid.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <optional>
#include <queue>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

void check_parameters(const SkeletonParameters& p) {
  std::ostringstream problem;
  if (!(p.min_component_volume_mm3 >= 0)) problem << "min_component_volume_mm3 = " << p.min_component_volume_mm3 << " (need >= 0); ";
  if (!(p.min_branch_length_mm >= 0)) problem << "min_branch_length_mm = " << p.min_branch_length_mm << " (need >= 0); ";
  if (!(p.dbf_exponent > 0) || !std::isfinite(p.dbf_exponent)) problem << "dbf_exponent = " << p.dbf_exponent << " (need > 0); ";
  if (!(p.coverage_scale >= 1) || !std::isfinite(p.coverage_scale))
    problem << "coverage_scale = " << p.coverage_scale << " (need >= 1); ";
  if (!(p.resample_spacing_mm > 0)) problem << "resample_spacing_mm = " << p.resample_spacing_mm << " (need > 0); ";
  if (!(p.smoothing.knot_spacing_mm > 0)) problem << "smoothing.knot_spacing_mm = " << p.smoothing.knot_spacing_mm << " (need > 0); ";
  if (!(p.smoothing.penalty > 0)) problem << "smoothing.penalty = " << p.smoothing.penalty << " (need > 0); ";
  if (!problem.str().empty()) throw std::invalid_argument("skeleton parameters: " + problem.str());
}

// Vessel voxels with compact ids 0..V-1 (in scan order), their DBF and 26-connected
// component labels.
struct VesselVoxels {
  std::vector<std::int32_t> id_of;  // per grid voxel: compact id or -1
  std::vector<std::int64_t> linear;  // per vessel voxel: grid index
  std::vector<float> dbf_mm;         // per vessel voxel
  std::vector<std::int32_t> component;
  std::vector<std::vector<std::int32_t>> members;  // per component, increasing ids
};

VesselVoxels label_vessel_voxels(const Volume<std::uint8_t>& mask, const ImageGrid& grid, const ScalarVolume& dbf) {
  VesselVoxels v;
  v.id_of.assign(mask.voxels.size(), -1);
  for (std::size_t n = 0; n < mask.voxels.size(); ++n)
    if (mask.voxels[n] != 0) {
      v.id_of[n] = static_cast<std::int32_t>(v.linear.size());
      v.linear.push_back(static_cast<std::int64_t>(n));
      v.dbf_mm.push_back(dbf.voxels[n]);
    }
  v.component.assign(v.linear.size(), -1);
  std::vector<std::int32_t> stack;
  for (std::int32_t seed = 0; seed < static_cast<std::int32_t>(v.linear.size()); ++seed) {
    if (v.component[static_cast<std::size_t>(seed)] >= 0) continue;
    const auto label = static_cast<std::int32_t>(v.members.size());
    v.members.emplace_back();
    auto& members = v.members.back();
    v.component[static_cast<std::size_t>(seed)] = label;
    stack.assign(1, seed);
    while (!stack.empty()) {
      const std::int32_t a = stack.back();
      stack.pop_back();
      members.push_back(a);
      const auto [i, j, k] = grid.ijk(v.linear[static_cast<std::size_t>(a)]);
      for (const auto& o : grid.neighbours()) {
        if (!grid.contains(i + o.di, j + o.dj, k + o.dk)) continue;
        const std::int32_t b = v.id_of[static_cast<std::size_t>(grid.linear(i + o.di, j + o.dj, k + o.dk))];
        if (b >= 0 && v.component[static_cast<std::size_t>(b)] < 0) {
          v.component[static_cast<std::size_t>(b)] = label;
          stack.push_back(b);
        }
      }
    }
    std::sort(members.begin(), members.end());
  }
  return v;
}

// The voxel skeleton being grown: edges between compact ids.
struct VoxelTree {
  std::vector<bool> in_tree;
  std::vector<std::array<std::int32_t, 2>> edges;
};

struct ComponentOutcome {
  int branches_added = 0;
  double longest_rejected_mm = 0;
};

// Wan et al. 2002 on one component (header, step 3).
class ComponentTracer {
 public:
  ComponentTracer(const ImageGrid& grid, const VesselVoxels& voxels, const SkeletonParameters& parameters, VoxelTree& tree)
      : grid_(grid), v_(voxels), p_(parameters), tree_(tree) {
    const std::size_t n = voxels.linear.size();
    cost_.assign(n, std::numeric_limits<double>::infinity());
    path_mm_.assign(n, 0.0);
    parent_.assign(n, -1);
    covered_.assign(n, false);
  }

  ComponentOutcome trace(int component) {
    const auto& members = v_.members[static_cast<std::size_t>(component)];
    std::int32_t root = members.front();
    for (std::int32_t a : members)
      if (v_.dbf_mm[static_cast<std::size_t>(a)] > v_.dbf_mm[static_cast<std::size_t>(root)]) root = a;
    dijkstra(root);
    std::vector<std::int32_t> order = members;
    std::stable_sort(order.begin(), order.end(), [&](std::int32_t a, std::int32_t b) {
      return path_mm_[static_cast<std::size_t>(a)] > path_mm_[static_cast<std::size_t>(b)];
    });
    tree_.in_tree[static_cast<std::size_t>(root)] = true;
    cover_around(root, component);
    ComponentOutcome outcome;
    std::vector<std::int32_t> path;
    for (std::int32_t candidate : order) {
      if (covered_[static_cast<std::size_t>(candidate)]) continue;
      path.clear();
      for (std::int32_t a = candidate; !tree_.in_tree[static_cast<std::size_t>(a)]; a = parent_[static_cast<std::size_t>(a)])
        path.push_back(a);
      path.push_back(path.empty() ? candidate : parent_[static_cast<std::size_t>(path.back())]);
      std::reverse(path.begin(), path.end());  // path[0] is on the tree, path.back() the candidate
      for (std::int32_t a : path) cover_around(a, component);
      const std::size_t end = trimmed_end(path, candidate);
      double length = 0;
      for (std::size_t q = 1; q <= end; ++q)
        length += distance_mm(grid_.ras(v_.linear[static_cast<std::size_t>(path[q - 1])]),
                              grid_.ras(v_.linear[static_cast<std::size_t>(path[q])]));
      // Beyond the parent vessel's surface: the join voxel's DBF is the parent's radius.
      if (path[0] != root) length -= v_.dbf_mm[static_cast<std::size_t>(path[0])];
      if (end == 0 || length < p_.min_branch_length_mm) {
        outcome.longest_rejected_mm = std::max(outcome.longest_rejected_mm, length);
        continue;
      }
      for (std::size_t q = 1; q <= end; ++q) {
        tree_.in_tree[static_cast<std::size_t>(path[q])] = true;
        tree_.edges.push_back({path[q - 1], path[q]});
      }
      ++outcome.branches_added;
    }
    if (outcome.branches_added == 0) tree_.in_tree[static_cast<std::size_t>(root)] = false;
    return outcome;
  }

 private:
  // Tip trimming: index of the first voxel of path (path[0] on the tree side) whose maximal
  // ball (radius DBF) holds the tip voxel; the tip itself qualifies, so the scan stops.
  std::size_t trimmed_end(const std::vector<std::int32_t>& path, std::int32_t tip_voxel) const {
    const auto tip = grid_.ras(v_.linear[static_cast<std::size_t>(tip_voxel)]);
    std::size_t end = 0;
    while (distance_mm(grid_.ras(v_.linear[static_cast<std::size_t>(path[end])]), tip) >=
           v_.dbf_mm[static_cast<std::size_t>(path[end])])
      ++end;
    return end;
  }

  // Minimum-cost paths to the root (edge cost length_mm / mean DBF^dbf_exponent) and their lengths.
  void dijkstra(std::int32_t root) {
    using Entry = std::pair<double, std::int32_t>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
    cost_[static_cast<std::size_t>(root)] = 0;
    queue.push({0.0, root});
    while (!queue.empty()) {
      const auto [c, a] = queue.top();
      queue.pop();
      if (c > cost_[static_cast<std::size_t>(a)]) continue;
      const auto [i, j, k] = grid_.ijk(v_.linear[static_cast<std::size_t>(a)]);
      const double dbf_a = v_.dbf_mm[static_cast<std::size_t>(a)];
      for (const auto& o : grid_.neighbours()) {
        if (!grid_.contains(i + o.di, j + o.dj, k + o.dk)) continue;
        const std::int32_t b = v_.id_of[static_cast<std::size_t>(grid_.linear(i + o.di, j + o.dj, k + o.dk))];
        if (b < 0) continue;
        const double mean_dbf = 0.5 * (dbf_a + v_.dbf_mm[static_cast<std::size_t>(b)]);
        const double step = o.length_mm / (p_.dbf_exponent == 2.0 ? mean_dbf * mean_dbf : std::pow(mean_dbf, p_.dbf_exponent));
        if (c + step < cost_[static_cast<std::size_t>(b)]) {
          cost_[static_cast<std::size_t>(b)] = c + step;
          parent_[static_cast<std::size_t>(b)] = a;
          path_mm_[static_cast<std::size_t>(b)] = path_mm_[static_cast<std::size_t>(a)] + o.length_mm;
          queue.push({c + step, b});
        }
      }
    }
  }

  // Covers the voxels of `component` within coverage_scale * DBF(a) of voxel a.
  void cover_around(std::int32_t a, int component) {
    const double radius = p_.coverage_scale * v_.dbf_mm[static_cast<std::size_t>(a)];
    const auto [i, j, k] = grid_.ijk(v_.linear[static_cast<std::size_t>(a)]);
    const auto& s = grid_.spacing_mm();
    const auto half = [&](int d) { return static_cast<std::int64_t>(std::floor(radius / s[d])); };
    const std::int64_t hi = half(0), hj = half(1), hk = half(2);
    for (std::int64_t dk = -hk; dk <= hk; ++dk)
      for (std::int64_t dj = -hj; dj <= hj; ++dj)
        for (std::int64_t di = -hi; di <= hi; ++di) {
          if (!grid_.contains(i + di, j + dj, k + dk)) continue;
          const double d2 = di * di * s[0] * s[0] + dj * dj * s[1] * s[1] + dk * dk * s[2] * s[2];
          if (d2 > radius * radius) continue;
          const std::int32_t b = v_.id_of[static_cast<std::size_t>(grid_.linear(i + di, j + dj, k + dk))];
          if (b >= 0 && v_.component[static_cast<std::size_t>(b)] == component) covered_[static_cast<std::size_t>(b)] = true;
        }
  }

  const ImageGrid& grid_;
  const VesselVoxels& v_;
  const SkeletonParameters& p_;
  VoxelTree& tree_;
  std::vector<double> cost_;
  std::vector<double> path_mm_;
  std::vector<std::int32_t> parent_;
  std::vector<bool> covered_;
};

// Step 4: the voxel tree cut into chains between points of degree != 2, each smoothed and
// resampled; the chain ends are shared points.
SkeletonGraph smooth_tree(const ImageGrid& grid, const VesselVoxels& v, const VoxelTree& tree,
                          const SkeletonParameters& p, SkeletonGraph& voxel_skeleton) {
  const double half_voxel = 0.5 * grid.min_spacing_mm();
  auto radius_of = [&](std::int32_t a) {
    return std::max(static_cast<double>(v.dbf_mm[static_cast<std::size_t>(a)]) - half_voxel, half_voxel);
  };
  std::vector<std::vector<std::int32_t>> adjacent(v.linear.size());
  for (const auto& [a, b] : tree.edges) {
    adjacent[static_cast<std::size_t>(a)].push_back(b);
    adjacent[static_cast<std::size_t>(b)].push_back(a);
  }
  // The voxel skeleton as a graph.
  std::vector<int> voxel_index(v.linear.size(), -1);
  for (std::size_t a = 0; a < v.linear.size(); ++a)
    if (tree.in_tree[a]) {
      voxel_index[a] = static_cast<int>(voxel_skeleton.points_ras_mm.size());
      voxel_skeleton.points_ras_mm.push_back(grid.ras(v.linear[a]));
      voxel_skeleton.radii_mm.push_back(radius_of(static_cast<std::int32_t>(a)));
    }
  for (const auto& [a, b] : tree.edges)
    voxel_skeleton.edges.push_back({voxel_index[static_cast<std::size_t>(a)], voxel_index[static_cast<std::size_t>(b)]});

  SkeletonGraph out;
  std::vector<int> node_index(v.linear.size(), -1);
  auto is_node = [&](std::int32_t a) { return adjacent[static_cast<std::size_t>(a)].size() != 2; };
  auto node = [&](std::int32_t a) {
    int& index = node_index[static_cast<std::size_t>(a)];
    if (index < 0) {
      index = static_cast<int>(out.points_ras_mm.size());
      out.points_ras_mm.push_back(grid.ras(v.linear[static_cast<std::size_t>(a)]));
      out.radii_mm.push_back(radius_of(a));
    }
    return index;
  };
  std::vector<bool> walked(v.linear.size(), false);
  std::vector<std::int32_t> chain;
  std::vector<std::array<double, 3>> chain_mm;
  for (std::int32_t start = 0; start < static_cast<std::int32_t>(v.linear.size()); ++start) {
    if (!tree.in_tree[static_cast<std::size_t>(start)] || !is_node(start)) continue;
    for (std::int32_t next : adjacent[static_cast<std::size_t>(start)]) {
      if (is_node(next) ? next < start : walked[static_cast<std::size_t>(next)]) continue;
      chain.assign(1, start);
      std::int32_t previous = start, current = next;
      while (!is_node(current)) {
        walked[static_cast<std::size_t>(current)] = true;
        chain.push_back(current);
        const auto& n = adjacent[static_cast<std::size_t>(current)];
        const std::int32_t following = n[0] == previous ? n[1] : n[0];
        previous = current;
        current = following;
      }
      chain.push_back(current);
      chain_mm.clear();
      std::vector<double> chain_arc(1, 0.0);
      for (std::int32_t a : chain) {
        chain_mm.push_back(grid.ras(v.linear[static_cast<std::size_t>(a)]));
        if (chain_mm.size() > 1) chain_arc.push_back(chain_arc.back() + distance_mm(chain_mm[chain_mm.size() - 2], chain_mm.back()));
      }
      const ResampledCurve curve = smooth_and_resample(chain_mm, p.resample_spacing_mm, p.smoothing);
      int previous_point = node(chain.front());
      const int last_point = node(chain.back());
      std::size_t q = 0;
      for (std::size_t s = 1; s + 1 < curve.points_mm.size(); ++s) {
        const double u = curve.input_arc_mm[s];
        while (q + 2 < chain_arc.size() && chain_arc[q + 1] < u) ++q;
        const double span = chain_arc[q + 1] - chain_arc[q];
        const double f = span > 0 ? std::clamp((u - chain_arc[q]) / span, 0.0, 1.0) : 0.0;
        const int point = static_cast<int>(out.points_ras_mm.size());
        out.points_ras_mm.push_back(curve.points_mm[s]);
        out.radii_mm.push_back((1 - f) * radius_of(chain[q]) + f * radius_of(chain[q + 1]));
        out.edges.push_back({previous_point, point});
        previous_point = point;
      }
      out.edges.push_back({previous_point, last_point});
    }
  }
  return out;
}

}  // namespace

GraphTopology graph_topology(const SkeletonGraph& graph) {
  const std::size_t P = graph.points_ras_mm.size();
  std::vector<int> degree(P, 0);
  std::vector<std::size_t> root(P);
  std::iota(root.begin(), root.end(), 0);
  std::function<std::size_t(std::size_t)> find = [&](std::size_t a) { return root[a] == a ? a : root[a] = find(root[a]); };
  for (const auto& [a, b] : graph.edges) {
    if (a == b) continue;
    ++degree[static_cast<std::size_t>(a)];
    ++degree[static_cast<std::size_t>(b)];
    root[find(static_cast<std::size_t>(a))] = find(static_cast<std::size_t>(b));
  }
  GraphTopology t;
  int node_degrees = 0;
  std::vector<bool> component_has_node(P, false);
  for (std::size_t p = 0; p < P; ++p) {
    if (degree[p] == 1) ++t.ends;
    if (degree[p] >= 3) ++t.junctions;
    if (degree[p] != 2) {
      node_degrees += degree[p];
      component_has_node[find(p)] = true;
    }
  }
  int loops = 0;  // components made only of degree-2 points: one closed chain each
  for (std::size_t p = 0; p < P; ++p)
    if (find(p) == p && !component_has_node[p]) ++loops;
  t.branches = node_degrees / 2 + loops;
  return t;
}

namespace {

// The block of `mask` holding its vessel voxels plus one voxel of margin (clipped to the
// volume), with its own geometry; empty when that block is the whole volume. The DBF is
// unchanged by the crop: for a vessel voxel v and a background voxel b outside the block,
// clamping b's index into the block gives a margin voxel, background too, no farther from v.
// Scan order, hence every tie-break, is kept. Saves time on a large US volume whose
// vessels fill part of it.
std::optional<Volume<std::uint8_t>> vessel_block(const Volume<std::uint8_t>& mask) {
  std::array<std::int64_t, 3> lo{mask.size}, hi{-1, -1, -1};
  for (std::int64_t k = 0; k < mask.size[2]; ++k)
    for (std::int64_t j = 0; j < mask.size[1]; ++j) {
      const std::uint8_t* row = &mask.voxels[mask.linear_index(0, j, k)];
      for (std::int64_t i = 0; i < mask.size[0]; ++i)
        if (row[i] != 0) {
          lo = {std::min(lo[0], i), std::min(lo[1], j), std::min(lo[2], k)};
          hi = {std::max(hi[0], i), std::max(hi[1], j), std::max(hi[2], k)};
        }
    }
  std::array<std::int64_t, 3> size{};
  for (int d = 0; d < 3; ++d) {
    lo[d] = std::max<std::int64_t>(0, lo[d] - 1);
    hi[d] = std::min(mask.size[d] - 1, hi[d] + 1);
    size[d] = hi[d] - lo[d] + 1;
    if (size[d] < 2) return std::nullopt;
  }
  if (size == mask.size) return std::nullopt;
  const auto origin = mask.ras_of_index(static_cast<double>(lo[0]), static_cast<double>(lo[1]), static_cast<double>(lo[2]));
  auto X = mask.X_ras_ijk;
  X[3] = origin[0];
  X[7] = origin[1];
  X[11] = origin[2];
  Volume<std::uint8_t> block = make_volume<std::uint8_t>(size, X);
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j) {
      const std::uint8_t* row = &mask.voxels[mask.linear_index(lo[0], lo[1] + j, lo[2] + k)];
      std::copy(row, row + size[0], &block.voxels[block.linear_index(0, j, k)]);
    }
  return block;
}

SkeletonResult skeletonize_block(const Volume<std::uint8_t>& mask, const SkeletonParameters& parameters);

}  // namespace

SkeletonResult skeletonize(const Volume<std::uint8_t>& mask, const SkeletonParameters& parameters) {
  check_parameters(parameters);
  const ImageGrid grid(mask, "vessel mask");
  if (std::none_of(mask.voxels.begin(), mask.voxels.end(), [](std::uint8_t x) { return x != 0; })) {
    std::ostringstream s;
    s << "vessel mask: empty (none of its " << mask.voxels.size() << " voxels is a vessel voxel)";
    throw std::invalid_argument(s.str());
  }
  const std::optional<Volume<std::uint8_t>> block = vessel_block(mask);
  return skeletonize_block(block ? *block : mask, parameters);
}

namespace {

SkeletonResult skeletonize_block(const Volume<std::uint8_t>& mask, const SkeletonParameters& parameters) {
  const ImageGrid grid(mask, "vessel mask");
  const ScalarVolume dbf = distance_from_boundary_mm(mask);
  const VesselVoxels voxels = label_vessel_voxels(mask, grid, dbf);

  SkeletonResult result;
  result.components_found = static_cast<int>(voxels.members.size());
  VoxelTree tree;
  tree.in_tree.assign(voxels.linear.size(), false);
  ComponentTracer tracer(grid, voxels, parameters, tree);
  double largest_mm3 = 0, longest_rejected_mm = 0;
  for (int c = 0; c < result.components_found; ++c) {
    const double volume_mm3 = static_cast<double>(voxels.members[static_cast<std::size_t>(c)].size()) * grid.voxel_volume_mm3();
    largest_mm3 = std::max(largest_mm3, volume_mm3);
    if (volume_mm3 < parameters.min_component_volume_mm3) continue;
    const ComponentOutcome outcome = tracer.trace(c);
    longest_rejected_mm = std::max(longest_rejected_mm, outcome.longest_rejected_mm);
    if (outcome.branches_added > 0) ++result.components_kept;
  }
  if (result.components_kept == 0) {
    std::ostringstream s;
    s << "vessel mask: no skeleton branch found in " << result.components_found << " component(s); largest "
      << largest_mm3 << " mm^3 (min_component_volume_mm3 = " << parameters.min_component_volume_mm3
      << "), longest branch " << longest_rejected_mm << " mm (min_branch_length_mm = " << parameters.min_branch_length_mm
      << ")";
    throw std::runtime_error(s.str());
  }
  result.graph = smooth_tree(grid, voxels, tree, parameters, result.voxel_skeleton);
  const GraphTopology topology = graph_topology(result.graph);
  result.branches = topology.branches;
  result.junctions = topology.junctions;
  result.ends = topology.ends;
  return result;
}

}  // namespace

SkeletonResult skeletonize(const ScalarVolume& volume, float threshold, const SkeletonParameters& parameters) {
  ImageGrid(volume, "vessel volume");
  Volume<std::uint8_t> mask = make_volume<std::uint8_t>(volume.size, volume.X_ras_ijk);
  for (std::size_t n = 0; n < volume.voxels.size(); ++n) mask.voxels[n] = volume.voxels[n] >= threshold ? 1 : 0;
  return skeletonize(mask, parameters);
}

}  // namespace brainshift
