// What the mesh repair tests (flips, splits, node moves) check a repaired mesh against.
#pragma once

#include "core/tet_mesh.h"

#include <algorithm>
#include <array>
#include <set>
#include <vector>

namespace brainshift::test {

// The sum of the tets' signed volumes (mm^3): the region a repair must keep.
inline double total_volume(const TetMesh& m) {
  double v = 0;
  for (int t = 0; t < m.tet_count(); ++t) v += m.signed_volume(t, m.rest_positions_mm);
  return v;
}

// The boundary faces as sorted node triples.
inline std::set<std::array<int, 3>> boundary_face_set(const TetMesh& m) {
  const auto faces = boundary_faces(m);
  std::set<std::array<int, 3>> out;
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    std::array<int, 3> key = {faces(f, 0), faces(f, 1), faces(f, 2)};
    std::sort(key.begin(), key.end());
    out.insert(key);
  }
  return out;
}

// The number of tets each node belongs to (#N).
inline std::vector<int> tets_per_node(const TetMesh& m) {
  std::vector<int> count(m.node_count(), 0);
  for (int t = 0; t < m.tet_count(); ++t)
    for (int c = 0; c < 4; ++c) ++count[m.tets(t, c)];
  return count;
}

}  // namespace brainshift::test
