#include "preop/phantom/vascular_tree.h"

#include "core/spatial_search.h"
#include "preop/phantom/label_numbers.h"
#include "preop/phantom/seeding.h"

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace brainshift {
namespace {

std::array<double, 3> to_array(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

struct Confinement {
  const Anatomy& anatomy;
  double side;  // +1 or -1: the tumor's hemisphere (sign of x - midline)
  bool tissue(const Eigen::Vector3d& p) const {
    return label_at(anatomy.labels, to_array(p)) == phantom_labels::kBrain && side * (p.x() - anatomy.midline_x_mm) > 0;
  }
  // p and the six points 1 mm from it along the axes are in the hemisphere's cerebrum.
  bool admits(const Eigen::Vector3d& p) const {
    if (!tissue(p)) return false;
    for (int a = 0; a < 3; ++a) {
      for (double s : {-1.0, 1.0}) {
        Eigen::Vector3d q = p;
        q[a] += s;
        if (!tissue(q)) return false;
      }
    }
    return true;
  }
};

struct Node {
  Eigen::Vector3d p;
  int parent;
};

}  // namespace

std::vector<int> node_degrees(const SkeletonGraph& graph) {
  std::vector<int> degree(graph.points_ras_mm.size(), 0);
  for (const auto& e : graph.edges) ++degree[e[0]], ++degree[e[1]];
  return degree;
}

SkeletonGraph grow_vascular_tree(const Anatomy& anatomy, const Tumor& tumor, const VascularTreeOptions& o,
                                 std::uint64_t seed) {
  if (o.attractor_count < 1 || !(o.region_radius_mm > 0) || o.root_count < 1 || !(o.step_mm > 0) ||
      !(o.kill_radius_mm > o.step_mm) || !(o.leaf_radius_mm > 0) || !(o.max_radius_mm >= o.leaf_radius_mm) ||
      !(o.shell_fraction >= 0 && o.shell_fraction <= 1)) {
    throw std::invalid_argument("vascular tree options out of range (attractors " + std::to_string(o.attractor_count) +
                                ", region " + std::to_string(o.region_radius_mm) + " mm, step " +
                                std::to_string(o.step_mm) + " mm, kill radius " + std::to_string(o.kill_radius_mm) +
                                " mm must exceed the step)");
  }
  std::mt19937_64 rng(derive_seed(seed, "vascular-tree"));
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Eigen::Vector3d centre(tumor.centre_ras_mm[0], tumor.centre_ras_mm[1], tumor.centre_ras_mm[2]);
  const Confinement confine{anatomy, centre.x() >= anatomy.midline_x_mm ? 1.0 : -1.0};

  // Attractors.
  std::vector<Eigen::Vector3d> attractors;
  const int shell_count = static_cast<int>(std::lround(o.shell_fraction * o.attractor_count));
  for (long tries = 0; static_cast<int>(attractors.size()) < o.attractor_count && tries < 200L * o.attractor_count; ++tries) {
    const bool shell = static_cast<int>(attractors.size()) < shell_count;
    Eigen::Vector3d p;
    if (shell) {
      Eigen::Vector3d d(gauss(rng), gauss(rng), gauss(rng));
      d.normalize();
      const double r = tumor.radius_mm(to_array(d)) + 1.0 + 0.5 * (uniform(rng) + 1) * o.shell_mm;
      p = centre + r * d;
    } else {
      p = centre + o.region_radius_mm * Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng));
      if ((p - centre).norm() > o.region_radius_mm) continue;
    }
    if (confine.tissue(p)) attractors.push_back(p);
  }
  if (attractors.empty()) throw std::runtime_error("vascular tree: no attractor point in the brain around the tumor");

  // Roots: the deep one toward the cerebrum centre, the cortical ones on the rim.
  std::vector<Node> nodes;
  const Eigen::Vector3d brain_centre(anatomy.centre_ras_mm[0], anatomy.centre_ras_mm[1], anatomy.centre_ras_mm[2]);
  {
    const Eigen::Vector3d toward = (brain_centre - centre).normalized();
    for (double t = o.region_radius_mm; t > 0; t -= 0.5) {
      const Eigen::Vector3d p = centre + t * toward;
      if (confine.admits(p)) {
        nodes.push_back({p, -1});
        break;
      }
    }
  }
  const Eigen::Vector3d outward =
      (Eigen::Vector3d(tumor.cortex_point_ras_mm[0], tumor.cortex_point_ras_mm[1], tumor.cortex_point_ras_mm[2]) - centre)
          .normalized();
  for (int r = 1, tries = 0; r < o.root_count && tries < 100; ++tries) {
    // A rim direction: mostly orthogonal to the outward axis, tilted outward.
    Eigen::Vector3d d(gauss(rng), gauss(rng), gauss(rng));
    d -= d.dot(outward) * outward;
    if (d.norm() < 1e-6) continue;
    d = (d.normalized() + 0.5 * outward).normalized();
    // From outside the brain inward along d until the first admitted point.
    for (double t = o.region_radius_mm + 20; t > 0; t -= 0.5) {
      const Eigen::Vector3d p = centre + t * d;
      if (t <= o.region_radius_mm && confine.admits(p)) {
        nodes.push_back({p, -1});
        ++r;
        break;
      }
    }
  }
  if (nodes.empty()) throw std::runtime_error("vascular tree: no root fits in the brain");

  // Space colonization.
  std::vector<bool> alive(attractors.size(), true);
  for (int iteration = 0; static_cast<int>(nodes.size()) < o.max_nodes; ++iteration) {
    std::vector<Eigen::Vector3d> node_points;
    node_points.reserve(nodes.size());
    for (const auto& n : nodes) node_points.push_back(n.p);
    const PointCloudIndex index(node_points);
    std::vector<Eigen::Vector3d> pull(nodes.size(), Eigen::Vector3d::Zero());
    std::vector<int> pulled_by(nodes.size(), 0);
    bool any_alive = false;
    for (std::size_t a = 0; a < attractors.size(); ++a) {
      if (!alive[a]) continue;
      double d2 = 0;
      const int n = index.nearest(attractors[a], &d2);
      if (d2 < o.kill_radius_mm * o.kill_radius_mm) {
        alive[a] = false;
        continue;
      }
      any_alive = true;
      pull[n] += (attractors[a] - nodes[n].p) / std::sqrt(d2);
      ++pulled_by[n];
    }
    if (!any_alive) break;
    bool grew = false;
    const std::size_t count = nodes.size();
    for (std::size_t n = 0; n < count && static_cast<int>(nodes.size()) < o.max_nodes; ++n) {
      if (pulled_by[n] == 0 || pull[n].norm() < 1e-9) continue;
      Eigen::Vector3d d = pull[n].normalized() + o.jitter * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
      d.normalize();
      const Eigen::Vector3d child = nodes[n].p + o.step_mm * d;
      if (!confine.admits(child)) continue;
      double d2 = 0;
      index.nearest(child, &d2);
      if (d2 < 0.25 * o.step_mm * o.step_mm) continue;  // would crowd an existing node
      nodes.push_back({child, static_cast<int>(n)});
      grew = true;
    }
    if (!grew) break;
  }

  // Children lists, then prune short twigs (leaf chains ending at a bifurcation).
  const int n_nodes = static_cast<int>(nodes.size());
  std::vector<std::vector<int>> children(n_nodes);
  for (int n = 0; n < n_nodes; ++n) {
    if (nodes[n].parent >= 0) children[nodes[n].parent].push_back(n);
  }
  std::vector<bool> keep(n_nodes, true);
  const int twig_nodes = static_cast<int>(std::ceil(o.min_twig_mm / o.step_mm));
  for (int n = 0; n < n_nodes; ++n) {
    if (!children[n].empty()) continue;
    std::vector<int> chain{n};
    int up = nodes[n].parent;
    while (up >= 0 && children[up].size() == 1 && nodes[up].parent >= 0) {
      chain.push_back(up);
      up = nodes[up].parent;
    }
    if (up >= 0 && children[up].size() >= 2 && static_cast<int>(chain.size()) < twig_nodes) {
      for (int c : chain) keep[c] = false;
    }
  }
  for (int n = 0; n < n_nodes; ++n) {
    auto& c = children[n];
    c.erase(std::remove_if(c.begin(), c.end(), [&](int x) { return !keep[x]; }), c.end());
  }

  // Murray radii, children before parents (children always have larger indices).
  std::vector<double> radius(n_nodes, 0);
  for (int n = n_nodes - 1; n >= 0; --n) {
    if (!keep[n]) continue;
    double cubes = 0;
    for (int c : children[n]) cubes += std::pow(radius[c], 3);
    radius[n] = children[n].empty() ? o.leaf_radius_mm : std::min(o.max_radius_mm, std::cbrt(cubes));
  }

  SkeletonGraph tree;
  std::vector<int> new_index(n_nodes, -1);
  for (int n = 0; n < n_nodes; ++n) {
    if (!keep[n]) continue;
    new_index[n] = static_cast<int>(tree.points_ras_mm.size());
    tree.points_ras_mm.push_back(to_array(nodes[n].p));
    tree.radii_mm.push_back(radius[n]);
    if (nodes[n].parent >= 0) tree.edges.push_back({new_index[nodes[n].parent], new_index[n]});
  }
  return tree;
}

}  // namespace brainshift
