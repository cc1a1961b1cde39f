#include "intraop/provenance.h"

#include "core/version.h"

#include <nlohmann/json.hpp>

namespace brainshift {
namespace {

nlohmann::json stages_json(const std::vector<TimedStage>& stages) {
  nlohmann::json j = nlohmann::json::array();
  for (const TimedStage& s : stages) j.push_back({{"name", s.name}, {"seconds", s.seconds}, {"summary", s.summary}});
  return j;
}

nlohmann::json transform_json(const RigidTransform& t) {
  nlohmann::json rotation = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rotation.push_back({t.rotation(r, 0), t.rotation(r, 1), t.rotation(r, 2)});
  return {{"rotation", rotation},
          {"translation_mm", {t.translation_mm.x(), t.translation_mm.y(), t.translation_mm.z()}}};
}

}  // namespace

double intraop_seconds(const UsExtraction& extraction, const IntraopResult& result, const IntraopOutputs& outputs) {
  double s = 0;
  for (const auto* stages : {&extraction.stages, &result.stages, &outputs.stages})
    for (const TimedStage& t : *stages) s += t.seconds;
  return s;
}

std::string provenance_json(const ProvenanceInputs& inputs, const Parameters& parameters,
                            const UsExtraction& extraction, const IntraopResult& result,
                            const IntraopOutputs& outputs, double write_seconds) {
  nlohmann::json j;
  j["software_version"] = software_version();
  j["case_id"] = inputs.case_id;
  j["method"] = to_string(result.method);
  j["frame"] = "RAS";
  // The vector files' components, as image_io writes them (brainshift evaluate reads this).
  j["component_frames"] = {{"displacement_field.nii", "LPS"}, {"grid_transform.nii", "LPS"}};
  j["units"] = {{"length", "mm"}, {"force", "N"}, {"time", "s"}};
  j["inputs"] = inputs.input_sha256;
  j["bundle"] = {{"path", inputs.bundle_path}, {"sha256", inputs.bundle_sha256}};
  j["parameters_yaml"] = to_yaml(parameters);
  j["extraction"] = {
      {"doppler_threshold", extraction.doppler_threshold},
      {"doppler_threshold_automatic", extraction.doppler_automatic},
      {"bmode_threshold", extraction.bmode_threshold},
      {"bmode_threshold_automatic", extraction.bmode_automatic},
      {"us_skeleton_points", extraction.vessels.points_ras_mm.size()},
      {"vessel_points", extraction.data.vessel_points_mm.rows()},
      {"footprint_points", extraction.data.footprint_mm.rows()},
      {"footprint_samples", extraction.data.footprint_dense_mm.rows()},
  };
  nlohmann::json reg;
  reg["warnings"] = result.warnings;
  reg["too_sparse"] = result.too_sparse;
  reg["fell_back_to_preop"] = result.fell_back_to_preop;
  reg["dropped_probe_rows"] = result.dropped_probe_rows;
  if (result.method == RegistrationMethod::kRigid) {
    reg["rigid"] = transform_json(result.rigid);
    reg["vessel_icp"] = {{"lts_ratio", result.vessel_icp.lts_ratio},
                         {"mean_distance_mm", result.vessel_icp.mean_distance_all_mm},
                         {"iterations", result.vessel_icp.iterations}};
  }
  if (result.method == RegistrationMethod::kBiomechanical) {
    const SolveReport& s = result.solve;
    reg["localization"] = {{"footprint_elevation_mm", result.footprint_elevation_mm},
                           {"suspected", result.localization_suspected},
                           {"prealigned", result.prealigned}};
    reg["prealignment"] = transform_json(result.prealignment);
    reg["craniotomy"] = {{"deactivated_dura_vertices", result.craniotomy.deactivated_dura_vertices.size()},
                         {"footprint_distance_before_mm", result.craniotomy.footprint_distance_mm},
                         {"footprint_elevation_mm", result.craniotomy.footprint_elevation_mm},
                         {"footprint_distance_after_mm", result.craniotomy.footprint_to_surface.mean_distance_all_mm}};
    reg["status"] = to_string(s.status);
    reg["converged"] = s.converged();
    reg["message"] = s.message;
    reg["steps"] = s.steps;
    reg["residual_mm"] = s.residual_mm;
    reg["violation_mm"] = s.violation_mm;
    reg["last_increment_mm"] = s.last_increment_mm;
    reg["largest_increment_mm"] = s.largest_increment_mm;
    reg["line_search_backtracks"] = s.line_search_backtracks;
    reg["rows_detected_at_step"] = s.rows_detected_at_step;
    reg["redetections"] = s.redetections;
    reg["fresh_residual_mm"] = s.fresh_residual_mm;
    reg["fresh_violation_mm"] = s.fresh_violation_mm;
    reg["active_set_iterations"] = s.active_set_iterations;
    reg["factorizations"] = s.factorizations;
    reg["pgs_fallbacks"] = s.pgs_fallbacks;
    reg["pgs_sweeps"] = s.pgs_sweeps;
    reg["unconverged_constraint_solves"] = s.unconverged_constraint_solves;
    reg["inverted_elements"] = s.inverted_elements;
    reg["barrier_elements"] = s.barrier_elements;
    reg["min_volume_ratio"] = s.min_volume_ratio;
    reg["solve_seconds"] = {{"elastic_forces", s.timings.forces_s},   {"free_motion", s.timings.free_motion_s},
                            {"detection", s.timings.detection_s},      {"compliance", s.timings.compliance_s},
                            {"constraint_solve", s.timings.constraint_solve_s},         {"corrective_motion", s.timings.corrective_s},
                            {"total", s.timings.total_s}};
    nlohmann::json kinds;
    for (int k = 0; k < kConstraintKindCount; ++k) {
      const ConstraintKindStats& c = s.by_kind[k];
      kinds[to_string(static_cast<ConstraintKind>(k))] = {{"rows", c.rows},
                                                          {"max_violation_mm", c.max_violation_mm},
                                                          {"at_force_bound", c.at_force_bound}};
    }
    reg["constraints"] = kinds;
    reg["vessel_filter"] = {{"candidates", s.vessel_filter.candidates},
                            {"kept", s.vessel_filter.kept()},
                            {"outliers_rejected", s.vessel_filter.rejected_distance},
                            {"duplicates_rejected", s.vessel_filter.rejected_same_segment},
                            {"edge_one_sided", s.vessel_filter.edge_one_sided},
                            {"median_distance_mm", s.vessel_filter.median_distance_mm}};
    reg["probe_filter"] = {{"candidates", s.probe_filter.candidates},
                           {"kept", s.probe_filter.kept()},
                           {"rough_rejected", s.probe_filter.rejected_rough},
                           {"outliers_rejected", s.probe_filter.rejected_outliers},
                           {"median_depth_mm", s.probe_filter.median_depth_mm}};
  }
  j["registration"] = reg;
  j["vacated_voxels"] = outputs.vacated_voxels;
  j["load_seconds"] = inputs.load_seconds;
  nlohmann::json stages = stages_json(extraction.stages);
  for (const auto& s : stages_json(result.stages)) stages.push_back(s);
  for (const auto& s : stages_json(outputs.stages)) stages.push_back(s);
  stages.push_back({{"name", "write"}, {"seconds", write_seconds}, {"summary", "output files"}});
  j["stages"] = stages;
  j["intraop_seconds"] = intraop_seconds(extraction, result, outputs) + write_seconds;
  return j.dump(2);
}

}  // namespace brainshift
