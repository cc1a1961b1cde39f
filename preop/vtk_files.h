// VTK XML files that 3D Slicer and ParaView open: tet meshes as .vtu, triangle surfaces and
// vessel skeletons (lines) as .vtp, with named per-point / per-cell arrays. Positions are
// written as given, in patient RAS mm (3D Slicer assumes LPS for model files it cannot tag:
// choose RAS when loading; each file carries a field "frame" = "RAS" that says so). Throws
// std::runtime_error naming the path when the file cannot be written.
#pragma once

#include "core/collision_models.h"
#include "core/tet_mesh.h"

#include <map>
#include <string>
#include <vector>

namespace brainshift {

using NamedArrays = std::map<std::string, std::vector<double>>;  // name -> one value per point/cell

// positions: #N x 3 (rest or deformed nodes).
void write_vtu(const std::string& path, const TetMesh& mesh, const Positions& positions,
               const NamedArrays& cell_arrays = {}, const NamedArrays& point_arrays = {});
// The point positions (#N x 3) of a .vtu that write_vtu wrote for `mesh` (a registration's
// deformed_mesh.vtu). Throws std::runtime_error naming the path when it cannot be read, or
// when its points or its tets are not those of `mesh`.
Positions read_vtu_positions(const std::string& path, const TetMesh& mesh);

void write_vtp_surface(const std::string& path, const Positions& vertices_mm, const Triangles& triangles,
                       const NamedArrays& point_arrays = {});
void write_vtp_lines(const std::string& path, const Positions& points_mm, const Edges& edges,
                     const NamedArrays& point_arrays = {});

}  // namespace brainshift
