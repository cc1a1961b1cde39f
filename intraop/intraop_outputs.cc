#include "intraop/intraop_outputs.h"

#include "imaging/image_io.h"
#include "intraop/image_update.h"
#include "preop/vtk_files.h"

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace fs = std::filesystem;

// Layers of extend_outside on a coarse field grid: the trilinear corners of a brain voxel
// near the surface lie within 2 coarse voxels of the model (field_spacing_bench: 2 mm
// spacing, p99 error 0.06-0.08 mm with 2 layers against 0.8-1.0 mm with none).
constexpr int kFieldExtensionVoxels = 2;

void tumor_surface(const TetMesh& mesh, const Positions& positions, Positions* vertices_mm, Triangles* triangles) {
  TetMesh tumor;
  tumor.rest_positions_mm = mesh.rest_positions_mm;
  std::vector<int> rows;
  for (int t = 0; t < mesh.tet_count(); ++t)
    if (mesh.labels[t] == TissueLabel::kTumor) rows.push_back(t);
  tumor.tets.resize(static_cast<Eigen::Index>(rows.size()), 4);
  for (std::size_t r = 0; r < rows.size(); ++r) tumor.tets.row(static_cast<Eigen::Index>(r)) = mesh.tets.row(rows[r]);
  const auto faces = boundary_faces(tumor);
  std::map<int, int> local;
  for (int f = 0; f < faces.rows(); ++f)
    for (int c = 0; c < 3; ++c) local.emplace(faces(f, c), 0);
  vertices_mm->resize(static_cast<Eigen::Index>(local.size()), 3);
  int next = 0;
  for (auto& [node, index] : local) {
    index = next;
    vertices_mm->row(next++) = positions.row(node);
  }
  triangles->resize(faces.rows(), 3);
  for (int f = 0; f < faces.rows(); ++f)
    for (int c = 0; c < 3; ++c) (*triangles)(f, c) = local.at(faces(f, c));
}

IntraopOutputs compute_intraop_outputs(const ModelBundle& bundle, const UsExtraction& extraction,
                                       const IntraopResult& result, const Parameters& parameters,
                                       const std::vector<std::pair<std::string, ScalarVolume>>& extra) {
  using Clock = std::chrono::steady_clock;
  auto start = Clock::now();
  const auto lap = [&] {
    const auto now = Clock::now();
    const double s = std::chrono::duration<double>(now - start).count();
    start = now;
    return s;
  };
  const TetMesh& mesh = bundle.model.mesh;
  const Positions& x = result.node_positions_mm;
  IntraopOutputs o;
  const VoxelGrid grid(bundle.mri);
  const double field_spacing_mm = parameters.intraop.field_spacing_mm;
  if (field_spacing_mm > 0) {
    ForwardDisplacementField forward = forward_displacement_field(mesh, x, resampled_grid(grid, field_spacing_mm));
    extend_outside(forward, kFieldExtensionVoxels);
    o.forward_displacement_mm = std::move(forward.displacement_mm);
  } else {
    o.forward_displacement_mm = forward_displacement_field(mesh, x, grid).displacement_mm;
  }
  const BackwardMap map = backward_map(mesh, x, grid);
  o.grid_transform_offset_mm = backward_displacement_field(map);
  o.vacated_voxels = map.vacated_count;
  o.stages.push_back({"field", lap(),
                      std::to_string(map.mapped_count) + " voxels mapped, " + std::to_string(map.vacated_count) +
                          " vacated by the brain"});
  const float background = static_cast<float>(parameters.intraop.background_value);
  o.warped_mri = warp_scalar(bundle.mri, map, background);
  o.warped_labels = warp_labels(bundle.labels, map, 0);
  for (const auto& [name, volume] : extra) o.warped_extra.emplace_back(name, warp_scalar(volume, mesh, x, background));
  const int surface_count = static_cast<int>(bundle.model.surface.vertices_mm.rows());
  o.surface_vertices_mm = result.collision_positions_mm.topRows(surface_count);
  o.vessel_points_mm = result.collision_positions_mm.bottomRows(result.collision_positions_mm.rows() - surface_count);
  o.node_positions_mm = x;
  o.us_vessels = extraction.vessels;
  o.us_vessel_points_mm = extraction.data.vessel_points_mm;
  const Positions& normals = extraction.data.vessel_edge_normals;
  for (Eigen::Index n = 0; n < o.us_vessel_points_mm.rows(); ++n)
    o.us_vessel_points_one_sided.push_back(normals.rows() != 0 && normals.row(n).squaredNorm() > 0 ? 1.0 : 0.0);
  o.us_footprint_mm = extraction.data.footprint_dense_mm;
  tumor_surface(mesh, x, &o.tumor_vertices_mm, &o.tumor_triangles);
  o.stages.push_back({"warp", lap(), "MRI, labels and " + std::to_string(extra.size()) + " other volumes warped"});
  return o;
}

void write_intraop_outputs(const std::string& folder, const ModelBundle& bundle, const IntraopOutputs& outputs,
                           const std::function<std::string(double write_seconds)>& provenance_json) {
  const auto start = std::chrono::steady_clock::now();
  const fs::path target(folder);
  fs::create_directories(target);  // throws naming the folder before anything is written
  const fs::path staging = target.string() + ".partial-" + std::to_string(::getpid());
  fs::remove_all(staging);
  fs::create_directories(staging);
  try {
    const auto at = [&](const std::string& name) { return (staging / name).string(); };
    // The two fields dominate the writing (2 x 85 MB on a 1 mm MRI grid): the second one
    // and the warped MRI go to another thread while this one writes the rest.
    std::future<void> second = std::async(std::launch::async, [&] {
      write_volume(at("grid_transform.nii"), outputs.grid_transform_offset_mm);
      write_volume(at("warped_mri.nii"), outputs.warped_mri);
    });
    write_volume(at("displacement_field.nii"), outputs.forward_displacement_mm);
    write_volume(at("warped_labels.nii"), outputs.warped_labels);
    for (const auto& [name, volume] : outputs.warped_extra) write_volume(at("warped_" + name + ".nii"), volume);
    const BrainModel& m = bundle.model;
    std::vector<double> tumor;
    for (int t = 0; t < m.mesh.tet_count(); ++t) tumor.push_back(m.mesh.labels[t] == TissueLabel::kTumor ? 1.0 : 0.0);
    NamedArrays displacement;
    for (const char* axis : {"displacement_r_mm", "displacement_a_mm", "displacement_s_mm"}) displacement[axis] = {};
    for (int n = 0; n < m.mesh.node_count(); ++n) {
      displacement["displacement_r_mm"].push_back(outputs.node_positions_mm(n, 0) - m.mesh.rest_positions_mm(n, 0));
      displacement["displacement_a_mm"].push_back(outputs.node_positions_mm(n, 1) - m.mesh.rest_positions_mm(n, 1));
      displacement["displacement_s_mm"].push_back(outputs.node_positions_mm(n, 2) - m.mesh.rest_positions_mm(n, 2));
    }
    write_vtu(at("deformed_mesh.vtu"), m.mesh, outputs.node_positions_mm, {{"tumor", tumor}}, displacement);
    write_vtp_surface(at("deformed_surface.vtp"), outputs.surface_vertices_mm, m.surface.triangles);
    write_vtp_lines(at("deformed_vessels.vtp"), outputs.vessel_points_mm, m.vessels.edges);
    write_vtp_surface(at("deformed_tumor.vtp"), outputs.tumor_vertices_mm, outputs.tumor_triangles);
    const VesselSkeleton us = to_vessel_skeleton(outputs.us_vessels);
    write_vtp_lines(at("us_vessels.vtp"), us.points_mm, us.edges);
    write_vtp_lines(at("us_vessel_points.vtp"), outputs.us_vessel_points_mm, Edges(0, 2),
                    {{"one_sided_across_edge", outputs.us_vessel_points_one_sided}});
    write_vtp_lines(at("us_footprint.vtp"), outputs.us_footprint_mm, Edges(0, 2));
    second.get();  // rethrows its failure
    const double write_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::ofstream provenance(at("provenance.json"));
    provenance << provenance_json(write_seconds) << "\n";
    if (!provenance) throw std::runtime_error("cannot write '" + at("provenance.json") + "'");
  } catch (...) {
    fs::remove_all(staging);
    throw;
  }
  for (const auto& entry : fs::directory_iterator(staging)) fs::rename(entry.path(), target / entry.path().filename());
  fs::remove_all(staging);
}

}  // namespace brainshift
