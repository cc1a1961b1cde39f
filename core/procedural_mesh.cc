#include "core/procedural_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace brainshift {
namespace {

// Kuhn subdivision: the six paths 0 -> e_a -> e_a + e_b -> 7 over the cell's corners
// (corner bit 0 = +x, bit 1 = +y, bit 2 = +z).
constexpr int kKuhnTets[6][4] = {{0, 1, 3, 7}, {0, 1, 5, 7}, {0, 2, 3, 7},
                                 {0, 2, 6, 7}, {0, 4, 5, 7}, {0, 4, 6, 7}};

struct Grid {
  int nx, ny, nz;
  Eigen::Vector3d origin, spacing;
  long node(int i, int j, int k) const { return (static_cast<long>(k) * (ny + 1) + j) * (nx + 1) + i; }
  Eigen::Vector3d position(int i, int j, int k) const {
    return origin + Eigen::Vector3d(i * spacing.x(), j * spacing.y(), k * spacing.z());
  }
};

template <class CellFilter>
TetMesh grid_mesh(const Grid& g, CellFilter keep) {
  std::vector<long> grid_to_node((g.nx + 1L) * (g.ny + 1L) * (g.nz + 1L), -1);
  std::vector<Eigen::Vector3d> nodes;
  std::vector<std::array<int, 4>> tets;
  for (int k = 0; k < g.nz; ++k) {
    for (int j = 0; j < g.ny; ++j) {
      for (int i = 0; i < g.nx; ++i) {
        if (!keep(g.position(i, j, k) + 0.5 * g.spacing)) continue;
        std::array<int, 8> corner;
        for (int c = 0; c < 8; ++c) {
          const int ci = i + (c & 1), cj = j + ((c >> 1) & 1), ck = k + ((c >> 2) & 1);
          long& id = grid_to_node[g.node(ci, cj, ck)];
          if (id < 0) {
            id = static_cast<long>(nodes.size());
            nodes.push_back(g.position(ci, cj, ck));
          }
          corner[c] = static_cast<int>(id);
        }
        for (const auto& t : kKuhnTets) {
          std::array<int, 4> tet{corner[t[0]], corner[t[1]], corner[t[2]], corner[t[3]]};
          const Eigen::Vector3d a = nodes[tet[0]], b = nodes[tet[1]], c = nodes[tet[2]], d = nodes[tet[3]];
          if ((b - a).dot((c - a).cross(d - a)) < 0) std::swap(tet[2], tet[3]);
          tets.push_back(tet);
        }
      }
    }
  }
  TetMesh mesh;
  mesh.rest_positions_mm.resize(nodes.size(), 3);
  for (std::size_t n = 0; n < nodes.size(); ++n) mesh.rest_positions_mm.row(n) = nodes[n].transpose();
  mesh.tets.resize(tets.size(), 4);
  for (std::size_t t = 0; t < tets.size(); ++t) mesh.tets.row(t) << tets[t][0], tets[t][1], tets[t][2], tets[t][3];
  mesh.labels.assign(tets.size(), TissueLabel::kBrain);
  mesh.materials.assign(tets.size(), Material{});
  return mesh;
}

// Moves the boundary nodes of the staircase onto the half ellipsoid along rays from
// the centre (nodes on the midline plane x = 0 only within that plane, and only when
// outside the rim), halving the move of the nodes of any tet that would shrink below 5% of its volume, so
// that the mesh surface approximates the smooth one and every tet stays positive.
void snap_boundary_to_hemi_ellipsoid(TetMesh& mesh, const Eigen::Vector3d& radii) {
  const auto faces = boundary_faces(mesh);
  std::vector<bool> on_boundary(mesh.node_count(), false);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) on_boundary[faces(f, k)] = true;
  }
  const Positions rest = mesh.rest_positions_mm;
  Positions target = rest;
  for (int n = 0; n < mesh.node_count(); ++n) {
    if (!on_boundary[n]) continue;
    Eigen::Vector3d p = rest.row(n).transpose();
    if (p.x() <= 0) {
      const double s = std::hypot(p.y() / radii.y(), p.z() / radii.z());
      if (s > 1) p.tail<2>() /= s;
    } else {
      p /= p.cwiseQuotient(radii).norm();
    }
    target.row(n) = p.transpose();
  }
  std::vector<double> fraction(mesh.node_count(), 1.0);
  constexpr int kHalvings = 12;
  for (int round = 0; round <= kHalvings; ++round) {
    for (int n = 0; n < mesh.node_count(); ++n) {
      mesh.rest_positions_mm.row(n) = rest.row(n) + fraction[n] * (target.row(n) - rest.row(n));
    }
    bool any = false;
    for (int t = 0; t < mesh.tet_count(); ++t) {
      // Keep every tet at least 5% of its grid volume (no slivers).
      if (mesh.signed_volume(t, mesh.rest_positions_mm) > 0.05 * mesh.signed_volume(t, rest)) continue;
      any = true;
      for (int k = 0; k < 4; ++k) fraction[mesh.tets(t, k)] *= 0.5;
    }
    if (!any) return;
  }
  mesh.rest_positions_mm = rest;  // could not snap without inverting: keep the staircase
}

}  // namespace

TetMesh make_box_mesh(const Eigen::Vector3d& origin_mm, const Eigen::Vector3d& size_mm, int nx, int ny, int nz) {
  if (nx < 1 || ny < 1 || nz < 1) {
    throw std::invalid_argument("box mesh needs at least one cell per axis, got " + std::to_string(nx) + " x " +
                                std::to_string(ny) + " x " + std::to_string(nz));
  }
  const Grid g{nx, ny, nz, origin_mm, size_mm.cwiseQuotient(Eigen::Vector3d(nx, ny, nz))};
  return grid_mesh(g, [](const Eigen::Vector3d&) { return true; });
}

TetMesh make_hemi_ellipsoid_mesh(const Eigen::Vector3d& radii_mm, double spacing_mm) {
  if (!(spacing_mm > 0) || !(radii_mm.minCoeff() > 0)) {
    throw std::invalid_argument("hemi-ellipsoid mesh needs positive radii and spacing (spacing " +
                                std::to_string(spacing_mm) + " mm)");
  }
  const int nx = static_cast<int>(std::ceil(radii_mm.x() / spacing_mm));
  const int ny = 2 * static_cast<int>(std::ceil(radii_mm.y() / spacing_mm));
  const int nz = 2 * static_cast<int>(std::ceil(radii_mm.z() / spacing_mm));
  const Grid g{nx, ny, nz, Eigen::Vector3d(0, -ny / 2 * spacing_mm, -nz / 2 * spacing_mm),
               Eigen::Vector3d::Constant(spacing_mm)};
  TetMesh mesh = grid_mesh(g, [&](const Eigen::Vector3d& centre) {
    return centre.cwiseQuotient(radii_mm).squaredNorm() <= 1.0;
  });
  snap_boundary_to_hemi_ellipsoid(mesh, radii_mm);
  return mesh;
}

SurfaceMesh make_ellipsoid_surface(const Eigen::Vector3d& radii_mm, int subdivision_level) {
  if (subdivision_level < 1 || subdivision_level > 6) {
    throw std::invalid_argument("icosphere subdivision level " + std::to_string(subdivision_level) +
                                " is outside [1, 6]");
  }
  const double t = (1 + std::sqrt(5.0)) / 2;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9}, {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8}, {3, 8, 9},
                                       {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (int level = 0; level < subdivision_level; ++level) {
    std::map<std::pair<int, int>, int> midpoint;
    auto middle = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto [it, inserted] = midpoint.emplace(key, static_cast<int>(v.size()));
      if (inserted) v.push_back((v[a] + v[b]).normalized());
      return it->second;
    };
    std::vector<std::array<int, 3>> next;
    next.reserve(4 * f.size());
    for (const auto& tri : f) {
      const int ab = middle(tri[0], tri[1]), bc = middle(tri[1], tri[2]), ca = middle(tri[2], tri[0]);
      next.push_back({tri[0], ab, ca});
      next.push_back({tri[1], bc, ab});
      next.push_back({tri[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    f = std::move(next);
  }
  SurfaceMesh s;
  s.vertices_mm.resize(v.size(), 3);
  for (std::size_t i = 0; i < v.size(); ++i) s.vertices_mm.row(i) = v[i].cwiseProduct(radii_mm).transpose();
  s.triangles.resize(f.size(), 3);
  for (std::size_t i = 0; i < f.size(); ++i) s.triangles.row(i) << f[i][0], f[i][1], f[i][2];
  return s;
}

SurfaceMesh make_hemi_ellipsoid_surface(const Eigen::Vector3d& radii_mm, int subdivision_level) {
  SurfaceMesh s = make_ellipsoid_surface(radii_mm, subdivision_level);
  s.vertices_mm.col(0) = s.vertices_mm.col(0).cwiseMax(0.0);  // the x < 0 half lies flat on the midline disc
  return s;
}

SurfaceMesh boundary_surface(const TetMesh& mesh) {
  const auto faces = boundary_faces(mesh);
  std::vector<int> compact(mesh.node_count(), -1);
  std::vector<int> used;
  SurfaceMesh s;
  s.triangles.resize(faces.rows(), 3);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      int& id = compact[faces(f, k)];
      if (id < 0) {
        id = static_cast<int>(used.size());
        used.push_back(faces(f, k));
      }
      s.triangles(f, k) = id;
    }
  }
  s.vertices_mm.resize(used.size(), 3);
  for (std::size_t v = 0; v < used.size(); ++v) s.vertices_mm.row(v) = mesh.rest_positions_mm.row(used[v]);
  return s;
}

}  // namespace brainshift
