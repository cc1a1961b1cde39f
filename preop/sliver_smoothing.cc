#include "preop/sliver_smoothing.h"

#include "core/mesh_quality.h"
#include "preop/tet_stars.h"

#include <algorithm>
#include <array>
#include <set>

namespace brainshift {
namespace {

using Corners = std::array<Eigen::Vector3d, 4>;

// The quality of node v's tets with v at p: the smallest dihedral angle (deg) and radius
// ratio, or a smallest angle of -1 when a tet would lose its orientation.
struct StarQuality {
  double min_dihedral_deg = -1;
  double min_radius_ratio = 0;
};

}  // namespace

SliverSmoothingReport smooth_interior_slivers(TetMesh& mesh, const std::vector<std::uint8_t>& subdomains,
                                              const SliverSmoothingOptions& options) {
  const int nodes = mesh.node_count(), tets = mesh.tet_count();
  std::vector<bool> fixed = boundary_nodes(mesh);
  const std::vector<std::vector<int>> stars = node_tets(mesh);
  for (int v = 0; v < nodes; ++v) {  // a node on a subdomain interface stays too
    const auto& star = stars[static_cast<std::size_t>(v)];
    for (int t : star) {
      if (subdomains[t] != subdomains[star[0]]) fixed[static_cast<std::size_t>(v)] = true;
    }
  }

  const auto corners = [&](int t, int v, const Eigen::Vector3d& p) {
    Corners x;
    for (int c = 0; c < 4; ++c) {
      const int n = mesh.tets(t, c);
      x[c] = n == v ? p : Eigen::Vector3d(mesh.rest_positions_mm.row(n).transpose());
    }
    return x;
  };
  const auto star_quality = [&](int v, const Eigen::Vector3d& p) {
    StarQuality q{180, 1};
    for (int t : stars[static_cast<std::size_t>(v)]) {
      const Corners x = corners(t, v, p);
      const double volume6 = (x[1] - x[0]).dot((x[2] - x[0]).cross(x[3] - x[0]));
      if ((volume6 > 0) != (mesh.signed_volume(t, mesh.rest_positions_mm) > 0)) return StarQuality{};
      q.min_dihedral_deg = std::min(q.min_dihedral_deg, min_dihedral_deg(x));
      q.min_radius_ratio = std::min(q.min_radius_ratio, radius_ratio(x));
    }
    return q;
  };
  // The candidate positions of the header for node v in sliver t.
  const auto candidates = [&](int v, int t) {
    const Eigen::Vector3d x = mesh.rest_positions_mm.row(v).transpose();
    std::set<int> neighbours;
    for (int s : stars[static_cast<std::size_t>(v)])
      for (int c = 0; c < 4; ++c)
        if (mesh.tets(s, c) != v) neighbours.insert(mesh.tets(s, c));
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
    double edge = 0;
    for (int n : neighbours) {
      const Eigen::Vector3d y = mesh.rest_positions_mm.row(n).transpose();
      centroid += y / static_cast<double>(neighbours.size());
      edge += (y - x).norm() / static_cast<double>(neighbours.size());
    }
    std::array<Eigen::Vector3d, 3> face;
    int k = 0;
    for (int c = 0; c < 4; ++c)
      if (mesh.tets(t, c) != v) face[k++] = mesh.rest_positions_mm.row(mesh.tets(t, c)).transpose();
    const Eigen::Vector3d normal = (face[1] - face[0]).cross(face[2] - face[0]).normalized();
    std::vector<Eigen::Vector3d> out;
    for (double s : {0.25, 0.5, 0.75, 1.0}) out.push_back(x + s * (centroid - x));
    for (double s : {0.05, 0.1, 0.2, 0.3}) {
      out.push_back(x + s * edge * normal);
      out.push_back(x - s * edge * normal);
    }
    return out;
  };

  SliverSmoothingReport report;
  for (int pass = 0; pass < options.max_passes; ++pass) {
    ++report.passes;
    int moves = 0;
    for (int t = 0; t < tets; ++t) {
      if (min_dihedral_deg(mesh, t) >= options.min_dihedral_deg) continue;
      for (int c = 0; c < 4; ++c) {
        const int v = mesh.tets(t, c);
        if (fixed[static_cast<std::size_t>(v)]) continue;
        const Eigen::Vector3d here = mesh.rest_positions_mm.row(v).transpose();
        const StarQuality now = star_quality(v, here);
        const double ratio_bound = std::min(options.min_radius_ratio, now.min_radius_ratio);
        StarQuality best = now;
        Eigen::Vector3d best_point = here;
        for (const Eigen::Vector3d& p : candidates(v, t)) {
          const StarQuality q = star_quality(v, p);
          if (q.min_dihedral_deg > best.min_dihedral_deg && q.min_radius_ratio >= ratio_bound) {
            best = q;
            best_point = p;
          }
        }
        if (best_point != here) {
          mesh.rest_positions_mm.row(v) = best_point.transpose();
          ++moves;
        }
      }
    }
    report.moves += moves;
    if (moves == 0) break;
  }
  return report;
}

}  // namespace brainshift
