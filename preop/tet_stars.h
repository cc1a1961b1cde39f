// The tets around each node of a tet mesh and which nodes lie on its boundary, for the
// repairs of the mesh gate (tet_splits.h, sliver_smoothing.h).
#pragma once

#include "core/tet_mesh.h"

#include <vector>

namespace brainshift {

// #N: the tets holding each node, in tet order.
std::vector<std::vector<int>> node_tets(const TetMesh& mesh);

// #N: whether each node is a corner of a boundary face (tet_mesh.h boundary_faces).
std::vector<bool> boundary_nodes(const TetMesh& mesh);

}  // namespace brainshift
