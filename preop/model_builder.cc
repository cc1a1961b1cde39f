#include "preop/model_builder.h"

#include "core/barycentric_mapping.h"
#include "core/registration_engine.h"
#include "imaging/centreline_refinement.h"
#include "imaging/mra_vessels.h"
#include "preop/boundary_conditions.h"
#include "preop/collision_surface.h"
#include "preop/label_mesher.h"
#include "preop/mesh_gate.h"
#include "preop/model_domain.h"

#include <Eigen/LU>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <tuple>

namespace brainshift {
namespace {

using Clock = std::chrono::steady_clock;

// Vessels on the cortex lie partly outside the segmented brain: the MRA mask keeps them.
constexpr double kMraMaskMarginMm = 3.0;

template <typename A, typename B>
void require_same_grid(const Volume<A>& a, const std::string& a_name, const Volume<B>& b, const std::string& b_name) {
  if (a.size != b.size) {
    std::ostringstream s;
    s << a_name << " is " << a.size[0] << "x" << a.size[1] << "x" << a.size[2] << " voxels but " << b_name << " is "
      << b.size[0] << "x" << b.size[1] << "x" << b.size[2] << ": the preop volumes must share one grid";
    throw std::invalid_argument(s.str());
  }
  for (int e = 0; e < 12; ++e) {
    if (std::abs(a.X_ras_ijk[e] - b.X_ras_ijk[e]) > 1e-3) {
      throw std::invalid_argument(a_name + " and " + b_name +
                                  " have different index-to-RAS matrices: the preop volumes must share one grid");
    }
  }
}

Eigen::Matrix4d matrix_of(const std::array<double, 16>& X) {
  return Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(X.data());
}

// The skeleton points flagged in `keep` and the edges between two kept points.
SkeletonGraph keep_points(const SkeletonGraph& graph, const std::vector<bool>& keep) {
  std::vector<int> new_index(graph.points_ras_mm.size(), -1);
  SkeletonGraph kept;
  for (std::size_t p = 0; p < graph.points_ras_mm.size(); ++p) {
    if (!keep[p]) continue;
    new_index[p] = static_cast<int>(kept.points_ras_mm.size());
    kept.points_ras_mm.push_back(graph.points_ras_mm[p]);
    if (!graph.radii_mm.empty()) kept.radii_mm.push_back(graph.radii_mm[p]);
  }
  for (const auto& e : graph.edges) {
    if (new_index[e[0]] >= 0 && new_index[e[1]] >= 0) kept.edges.push_back({new_index[e[0]], new_index[e[1]]});
  }
  return kept;
}

// Keeps the skeleton points that fall in a model voxel.
SkeletonGraph inside_model(const SkeletonGraph& graph, const Volume<std::uint8_t>& domain) {
  const Eigen::Matrix4d ijk_from_ras = matrix_of(domain.X_ras_ijk).inverse();
  std::vector<bool> keep(graph.points_ras_mm.size());
  for (std::size_t p = 0; p < graph.points_ras_mm.size(); ++p) {
    const auto& q = graph.points_ras_mm[p];
    const Eigen::Vector4d ijk = ijk_from_ras * Eigen::Vector4d(q[0], q[1], q[2], 1.0);
    std::array<std::int64_t, 3> v{};
    bool in = true;
    for (int c = 0; c < 3; ++c) {
      v[c] = std::llround(ijk(c));
      in = in && v[c] >= 0 && v[c] < domain.size[c];
    }
    keep[p] = in && domain.at(v[0], v[1], v[2]) != 0;
  }
  return keep_points(graph, keep);
}

// Keeps the skeleton points inside the FE mesh (barycentric weights >= -kMaxWeightOutside):
// the mesh approximates the label boundary to model.facet_distance_mm, and a point outside
// it would be attached by extrapolated weights (issue 12). *dropped counts the others.
constexpr double kMaxWeightOutside = 0.01;
SkeletonGraph inside_mesh(const SkeletonGraph& graph, const TetMesh& mesh, int* dropped) {
  Positions points(static_cast<Eigen::Index>(graph.points_ras_mm.size()), 3);
  for (std::size_t p = 0; p < graph.points_ras_mm.size(); ++p)
    for (int c = 0; c < 3; ++c) points(static_cast<Eigen::Index>(p), c) = graph.points_ras_mm[p][c];
  const BarycentricMapping mapping(mesh, points);
  std::vector<bool> keep(graph.points_ras_mm.size());
  *dropped = 0;
  for (std::size_t p = 0; p < keep.size(); ++p) {
    const auto& w = mapping.attachment(static_cast<int>(p)).weights;
    keep[p] = *std::min_element(w.begin(), w.end()) >= -kMaxWeightOutside;
    *dropped += !keep[p];
  }
  return keep_points(graph, keep);
}

// The MRA with every voxel outside the model (dilated by margin_mm) set to the MRA's
// minimum: scalp, sinuses and the other hemisphere are bright too, and would otherwise
// set the MIP thresholds of §5.1.4 and fill the MIPs.
ScalarVolume mask_to_model(const ScalarVolume& mra, const Volume<std::uint8_t>& domain, double margin_mm) {
  // Dilate the domain by margin_mm (in its own voxels, one separable max pass per axis).
  Volume<std::uint8_t> grown = domain;
  for (int axis = 0; axis < 3; ++axis) {
    const double spacing = std::sqrt(domain.X_ras_ijk[axis] * domain.X_ras_ijk[axis] +
                                     domain.X_ras_ijk[4 + axis] * domain.X_ras_ijk[4 + axis] +
                                     domain.X_ras_ijk[8 + axis] * domain.X_ras_ijk[8 + axis]);
    const int reach = static_cast<int>(std::ceil(margin_mm / spacing));
    const Volume<std::uint8_t> source = grown;
    for (std::int64_t k = 0; k < domain.size[2]; ++k)
      for (std::int64_t j = 0; j < domain.size[1]; ++j)
        for (std::int64_t i = 0; i < domain.size[0]; ++i) {
          if (source.at(i, j, k) == 0) continue;
          std::array<std::int64_t, 3> v{i, j, k};
          const std::int64_t centre = v[axis];
          for (std::int64_t d = std::max<std::int64_t>(0, centre - reach);
               d <= std::min<std::int64_t>(domain.size[axis] - 1, centre + reach); ++d) {
            v[axis] = d;
            grown.at(v[0], v[1], v[2]) = 1;
          }
        }
  }
  const Eigen::Matrix4d domain_ijk_from_mra_ijk = matrix_of(domain.X_ras_ijk).inverse() * matrix_of(mra.X_ras_ijk);
  float lowest = mra.voxels.empty() ? 0.0f : *std::min_element(mra.voxels.begin(), mra.voxels.end());
  ScalarVolume masked = mra;
  for (std::int64_t k = 0; k < mra.size[2]; ++k)
    for (std::int64_t j = 0; j < mra.size[1]; ++j)
      for (std::int64_t i = 0; i < mra.size[0]; ++i) {
        const Eigen::Vector4d q = domain_ijk_from_mra_ijk * Eigen::Vector4d(double(i), double(j), double(k), 1.0);
        bool in = true;
        std::array<std::int64_t, 3> v{};
        for (int c = 0; c < 3; ++c) {
          v[c] = std::llround(q(c));
          in = in && v[c] >= 0 && v[c] < domain.size[c];
        }
        if (!in || grown.at(v[0], v[1], v[2]) == 0) masked.at(i, j, k) = lowest;
      }
  return masked;
}

class StageTimer {
 public:
  StageTimer(BuildReport& report, const BuildProgress& progress, const std::function<bool()>& cancelled)
      : report_(report), progress_(progress), cancelled_(cancelled), start_(Clock::now()), total_start_(start_) {}
  void end(const std::string& name, const std::string& summary) {
    const auto now = Clock::now();
    report_.stages.push_back({name, std::chrono::duration<double>(now - start_).count(), summary});
    report_.total_seconds = std::chrono::duration<double>(now - total_start_).count();
    if (progress_) progress_(report_.stages.back());
    if (cancelled_ && cancelled_()) throw std::runtime_error("model build cancelled");
    start_ = Clock::now();
  }

 private:
  BuildReport& report_;
  const BuildProgress& progress_;
  const std::function<bool()>& cancelled_;
  Clock::time_point start_, total_start_;
};

}  // namespace

ModelBundle build_model(const PreopImages& images, const Parameters& parameters, const std::string& case_id,
                        BuildReport* report_out, const BuildProgress& progress,
                        const std::function<bool()>& cancelled, std::shared_ptr<const RegistrationEngine>* engine_out) {
  parameters.validate();
  BuildReport report;
  StageTimer timer(report, progress, cancelled);

  require_same_grid(images.labels, "the label volume", images.mri, "the MRI");
  if (images.mra.voxel_count() == 0 && images.given_vessels.points_ras_mm.empty())
    throw std::invalid_argument("the MRA volume is empty and no MRA vessel centrelines are given");
  timer.end("check", "MRI and labels share one grid");

  const ModelDomain domain = select_model_domain(images.labels, parameters.labels);
  {
    std::ostringstream s;
    s << domain.brain_voxels << " brain, " << domain.tumor_voxels << " tumor, " << domain.brainstem_voxels
      << " brainstem voxels on the tumor side of the falx plane; " << domain.islands << " detached pieces ("
      << domain.island_voxels << " voxels) dropped";
    timer.end("domain", s.str());
  }

  const ModelParameters& mp = parameters.model;
  LabelMeshingOptions meshing;
  meshing.cell_size_mm = mp.cell_size_mm;
  meshing.facet_size_mm = mp.cell_size_mm;
  meshing.fine_cell_size_mm = mp.tumor_cell_size_mm;
  meshing.fine_subdomain = static_cast<int>(ModelSubdomain::kTumor);
  meshing.facet_distance_mm = mp.facet_distance_mm;
  // CGAL's perturbation is random (model.mesh_seed) and can leave a sliver on a sharp
  // crease of the surface that no repair opens: 2 of the 6 suite meshes stopped at 9.2 and
  // 9.7 deg (issue 12). Such a mesh is made again with the next seeds, up to kMeshSeeds in
  // all: the first that passes the gate is kept, else the best (gate_rank).
  constexpr int kMeshSeeds = 4;
  const auto gate_rank = [](const MeshGateReport& g) {
    return std::make_tuple(g.passed, g.components == 1, -g.thin_boundary_nodes, g.min_dihedral_deg);
  };
  LabelMesh meshed;
  for (int attempt = 0; attempt < kMeshSeeds && !report.mesh_gate.passed; ++attempt) {
    meshing.seed = static_cast<std::uint64_t>(mp.mesh_seed) + static_cast<std::uint64_t>(attempt);
    LabelMesh candidate = mesh_label_volume(domain.subdomains, meshing);
    const MeshGateReport gate = repair_mesh_for_gate(candidate.mesh, candidate.subdomains, MeshGateOptions{});
    report.mesh_attempts = attempt + 1;
    if (attempt == 0 || gate_rank(gate) > gate_rank(report.mesh_gate)) {
      meshed = std::move(candidate);
      report.mesh_gate = gate;
      report.mesh_seed = static_cast<std::int64_t>(meshing.seed);
    }
  }
  // Refused: a mesh the solver cannot use (detached parts). A mesh short of the degree or
  // angle targets is used, and the build report says by how much.
  if (report.mesh_gate.components != 1) {
    throw std::runtime_error("the FE mesh fails the quality gate after repair: " + to_string(report.mesh_gate) +
                             " (try another model.mesh_seed or model.cell_size_mm)");
  }
  ModelBundle bundle;
  bundle.case_id = case_id;
  bundle.parameters = parameters;
  bundle.mri = images.mri;
  bundle.labels = images.labels;
  BrainModel& model = bundle.model;
  model.mesh = std::move(meshed.mesh);
  std::vector<bool> brainstem(meshed.subdomains.size());
  for (std::size_t t = 0; t < meshed.subdomains.size(); ++t) {
    const auto s = static_cast<ModelSubdomain>(meshed.subdomains[t]);
    model.mesh.labels.push_back(s == ModelSubdomain::kTumor ? TissueLabel::kTumor : TissueLabel::kBrain);
    brainstem[t] = s == ModelSubdomain::kBrainstem;
  }
  apply_material_parameters(model.mesh, parameters.material);
  model.mesh.validate();
  report.mesh_quality = mesh_quality(model.mesh);
  report.removed_tets = meshed.removed_tets;
  timer.end("mesh", to_string(report.mesh_quality) + "; " + std::to_string(meshed.removed_tets) +
                        " tets outside the largest face-connected component removed; " + to_string(report.mesh_gate) +
                        "; seed " + std::to_string(report.mesh_seed) + " (" + std::to_string(report.mesh_attempts) +
                        " of at most " + std::to_string(kMeshSeeds) + " meshings)");

  model.surface = make_collision_surface(model.mesh, mp.surface_spacing_mm);
  {
    std::ostringstream s;
    s << model.surface.vertices_mm.rows() << " vertices, " << model.surface.triangles.rows()
      << " triangles, mean edge " << mean_edge_length_mm(model.surface) << " mm";
    timer.end("surface", s.str());
  }

  BoundaryConditions bc = choose_boundary_conditions(model.mesh, brainstem, model.surface, domain.falx_points_mm,
                                                     domain.tentorium_points_mm, mp);
  model.omega_vertices = std::move(bc.omega_vertices);
  model.psi_vertices = std::move(bc.psi_vertices);
  model.fixed_nodes = std::move(bc.fixed_nodes);
  timer.end("conditions", std::to_string(model.omega_vertices.size()) + " Omega, " +
                              std::to_string(model.psi_vertices.size()) + " Psi vertices, " +
                              std::to_string(model.fixed_nodes.size()) + " fixed nodes");

  MraExtractionOptions mra;
  const Eigen::Vector3d centre = 0.5 * (domain.tumor_min_ras_mm + domain.tumor_max_ras_mm);
  const Eigen::Vector3d half = 0.5 * (domain.tumor_max_ras_mm - domain.tumor_min_ras_mm) +
                               Eigen::Vector3d::Constant(mp.mra_crop_margin_mm);
  mra.crop_centre_ras_mm = {centre.x(), centre.y(), centre.z()};
  mra.crop_half_extent_mm = {half.x(), half.y(), half.z()};
  mra.skeleton.resample_spacing_mm = mp.skeleton_spacing_mm;
  mra.refinement = centreline_refinement_of_radius(mp.mra_centreline_radius_mm);
  MraExtractionReport mra_report;
  const bool given = images.mra.voxel_count() == 0;
  int outside_mesh = 0;
  const SkeletonGraph skeleton = inside_mesh(
      inside_model(given ? images.given_vessels
                         : extract_mra_vessels(mask_to_model(images.mra, domain.subdomains, kMraMaskMarginMm), mra,
                                               &mra_report),
                   domain.subdomains),
      model.mesh, &outside_mesh);
  if (skeleton.points_ras_mm.empty()) {
    throw std::invalid_argument("no MRA vessel found inside the model around the tumor (crop margin " +
                                std::to_string(mp.mra_crop_margin_mm) + " mm)");
  }
  model.vessels = to_vessel_skeleton(skeleton);
  bundle.vessel_radii_mm = skeleton.radii_mm;
  report.mra_points_outside_mesh = outside_mesh;
  timer.end("vessels", std::to_string(skeleton.points_ras_mm.size()) + " skeleton points, " +
                           std::to_string(skeleton.edges.size()) + " edges inside the model (" +
                           std::to_string(outside_mesh) + " points outside the FE mesh dropped)" +
                           (given ? std::string(" (given centrelines)")
                                  : " (MIP threshold " + std::to_string(mra_report.threshold) +
                                        (mra.refinement ? "; " + std::to_string(mra_report.refinement.moved) +
                                                              " extracted centreline points refined, mean move " +
                                                              std::to_string(mra_report.refinement.mean_move_mm) + " mm"
                                                        : std::string()) +
                                        ")"));

  auto engine = std::make_shared<const RegistrationEngine>(model);
  bundle.compliance = engine->compliance();
  {
    const auto& t = engine->precompute_timings();
    std::ostringstream s;
    s << engine->collision_vertex_count() << " collision vertices; assembly " << t.assembly_s << " s, factorization "
      << t.factorization_s << " s, compliance " << t.compliance_s << " s";
    timer.end("compliance", s.str());
  }
  if (report_out) *report_out = report;
  if (engine_out) *engine_out = std::move(engine);
  return bundle;
}

}  // namespace brainshift
