#include "core/procedural_mesh.h"

#include <array>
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
  return grid_mesh(g, [&](const Eigen::Vector3d& c) { return c.cwiseQuotient(radii_mm).squaredNorm() <= 1.0; });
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
