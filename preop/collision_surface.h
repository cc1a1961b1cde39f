// The brain-surface collision mesh, also the dura mesh (§5.1.3, Fig. 2): the boundary of
// the FE mesh, decimated with VTK's quadric decimation to a target edge length, cleaned
// and oriented outward (counter-clockwise seen from outside), then every vertex projected
// back onto the FE boundary (its closest point there), so that the engine attaches each
// one to a boundary tet with weights in [0, 1] (barycentric mapping, eq. 4-6).
// Positions in patient RAS mm.
#pragma once

#include "core/collision_models.h"
#include "core/tet_mesh.h"

namespace brainshift {

// spacing_mm: target mean edge length; the boundary is left as it is when its edges are
// already that long. Throws std::runtime_error if decimation leaves no closed surface.
SurfaceMesh make_collision_surface(const TetMesh& mesh, double spacing_mm);

// Mean edge length (mm) of a triangle mesh.
double mean_edge_length_mm(const SurfaceMesh& surface);

}  // namespace brainshift
