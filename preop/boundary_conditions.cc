#include "preop/boundary_conditions.h"

#include "core/spatial_search.h"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>

namespace brainshift {

BoundaryConditions choose_boundary_conditions(const TetMesh& mesh, const std::vector<bool>& tet_is_brainstem,
                                              const SurfaceMesh& surface, const Positions& falx_points_mm,
                                              const Positions& tentorium_points_mm, const ModelParameters& model) {
  BoundaryConditions bc;
  Positions membranes(falx_points_mm.rows() + tentorium_points_mm.rows(), 3);
  membranes << falx_points_mm, tentorium_points_mm;
  const PointCloudIndex membrane_index(membranes);
  const double limit_mm2 = model.omega_distance_mm * model.omega_distance_mm;
  for (int v = 0; v < static_cast<int>(surface.vertices_mm.rows()); ++v) {
    double d2 = std::numeric_limits<double>::infinity();
    membrane_index.nearest(surface.vertices_mm.row(v).transpose(), &d2);
    (d2 <= limit_mm2 ? bc.omega_vertices : bc.psi_vertices).push_back(v);
  }
  if (bc.omega_vertices.empty()) {
    throw std::invalid_argument("no brain-surface vertex within model.omega_distance_mm = " +
                                std::to_string(model.omega_distance_mm) + " mm of the falx or tentorium");
  }
  if (bc.psi_vertices.empty()) {
    throw std::invalid_argument("every brain-surface vertex is within model.omega_distance_mm of the falx or "
                                "tentorium: no Psi contact is left");
  }

  double lowest_mm = std::numeric_limits<double>::infinity();
  for (int t = 0; t < mesh.tet_count(); ++t) {
    if (!tet_is_brainstem[t]) continue;
    for (int c = 0; c < 4; ++c) lowest_mm = std::min(lowest_mm, mesh.rest_positions_mm(mesh.tets(t, c), 2));
  }
  if (!std::isfinite(lowest_mm)) throw std::invalid_argument("the mesh has no brainstem tet: the model cannot be fixed");
  std::vector<bool> fixed(mesh.node_count(), false);
  for (int t = 0; t < mesh.tet_count(); ++t) {
    if (!tet_is_brainstem[t]) continue;
    for (int c = 0; c < 4; ++c) {
      const int n = mesh.tets(t, c);
      if (mesh.rest_positions_mm(n, 2) <= lowest_mm + model.fixed_base_height_mm) fixed[n] = true;
    }
  }
  for (int n = 0; n < mesh.node_count(); ++n)
    if (fixed[n]) bc.fixed_nodes.push_back(n);
  return bc;
}

}  // namespace brainshift
