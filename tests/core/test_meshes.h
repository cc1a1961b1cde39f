// Small meshes shared by the engine tests.
#pragma once

#include "core/procedural_mesh.h"
#include "core/tet_mesh.h"

namespace brainshift::test {

// A box [0, lx] x [0, ly] x [0, lz] mm of nx x ny x nz Kuhn cells with one material.
inline TetMesh box(double lx, double ly, double lz, int nx, int ny, int nz, Material m = {}) {
  TetMesh mesh = make_box_mesh(Eigen::Vector3d::Zero(), Eigen::Vector3d(lx, ly, lz), nx, ny, nz);
  mesh.materials.assign(mesh.tet_count(), m);
  return mesh;
}

// Nodes of `mesh` with coordinate `axis` equal to `value` (within 1e-9 mm).
inline std::vector<int> nodes_at(const TetMesh& mesh, int axis, double value) {
  std::vector<int> out;
  for (int n = 0; n < mesh.node_count(); ++n) {
    if (std::abs(mesh.rest_positions_mm(n, axis) - value) < 1e-9) out.push_back(n);
  }
  return out;
}

}  // namespace brainshift::test
