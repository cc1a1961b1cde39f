#include "preop/tet_stars.h"

namespace brainshift {

std::vector<std::vector<int>> node_tets(const TetMesh& mesh) {
  std::vector<std::vector<int>> stars(static_cast<std::size_t>(mesh.node_count()));
  for (int t = 0; t < mesh.tet_count(); ++t)
    for (int c = 0; c < 4; ++c) stars[static_cast<std::size_t>(mesh.tets(t, c))].push_back(t);
  return stars;
}

std::vector<bool> boundary_nodes(const TetMesh& mesh) {
  std::vector<bool> on_boundary(static_cast<std::size_t>(mesh.node_count()), false);
  const auto faces = boundary_faces(mesh);
  for (Eigen::Index f = 0; f < faces.rows(); ++f)
    for (int c = 0; c < 3; ++c) on_boundary[static_cast<std::size_t>(faces(f, c))] = true;
  return on_boundary;
}

}  // namespace brainshift
