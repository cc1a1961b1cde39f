#include "preop/model_export.h"

#include "preop/vtk_files.h"

#include <filesystem>

namespace brainshift {

void export_model_files(const ModelBundle& bundle, const std::string& folder) {
  std::filesystem::create_directories(folder);
  const BrainModel& m = bundle.model;
  std::vector<double> tumor, youngs;
  for (int t = 0; t < m.mesh.tet_count(); ++t) {
    tumor.push_back(m.mesh.labels[t] == TissueLabel::kTumor ? 1.0 : 0.0);
    youngs.push_back(m.mesh.materials[t].youngs_modulus_n_per_mm2);
  }
  std::vector<double> fixed(m.mesh.node_count(), 0.0);
  for (int n : m.fixed_nodes) fixed[n] = 1.0;
  write_vtu(folder + "/mesh.vtu", m.mesh, m.mesh.rest_positions_mm,
            {{"tumor", tumor}, {"youngs_modulus_n_per_mm2", youngs}}, {{"fixed", fixed}});
  std::vector<double> condition(m.surface.vertices_mm.rows(), 0.0);
  for (int v : m.omega_vertices) condition[v] = 1.0;
  for (int v : m.psi_vertices) condition[v] = 2.0;
  write_vtp_surface(folder + "/surface.vtp", m.surface.vertices_mm, m.surface.triangles, {{"condition", condition}});
  NamedArrays vessel_arrays;
  if (!bundle.vessel_radii_mm.empty()) vessel_arrays["radius_mm"] = bundle.vessel_radii_mm;
  write_vtp_lines(folder + "/vessels.vtp", m.vessels.points_mm, m.vessels.edges, vessel_arrays);
}

}  // namespace brainshift
