#include "cli/case_scoring.h"

#include "imaging/doppler_vessels.h"
#include "imaging/image_io.h"
#include "intraop/us_extraction.h"
#include "intraop/voxel_grid.h"

#include <fstream>

namespace brainshift::cli {

std::optional<TrueField> read_true_field(const CaseManifest& manifest, const Parameters& parameters) {
  if (!manifest.files.count("true_displacement")) return std::nullopt;
  const ComponentFrame frame =
      parse_component_frame(manifest.component_frame("true_displacement"), manifest.folder + "/case.json");
  return TrueField{read_vector_volume(manifest.path("true_displacement"), frame),
                   read_label_volume(manifest.path("labels")),
                   {parameters.labels.brain, parameters.labels.tumor}};
}

CaseReference read_case_reference(const CaseManifest& manifest, const Parameters& parameters) {
  CaseReference r{read_landmarks_json(manifest.path("landmarks")), read_true_field(manifest, parameters), std::nullopt};
  if (manifest.files.count("vessel_tree") && manifest.files.count("bmode")) {
    read_vessel_tree_json(manifest.path("vessel_tree"), &r.truth);
    r.us_view = read_scalar_volume(manifest.path("bmode"));
  }
  return r;
}

namespace {

// The part of the true tree whose nearest voxel of `volume` passes `keep`, written to `path`.
std::filesystem::path write_true_tree_part(const CaseReference& reference, const ScalarVolume& volume,
                                           const std::function<bool(float)>& keep, const std::filesystem::path& path) {
  std::filesystem::create_directories(path.parent_path());
  write_vessel_tree_json(tree_inside_volume(reference.truth.vessel_tree_after, volume, keep), path.string());
  return path;
}

void require_tree_and_view(const CaseReference& reference) {
  if (!reference.us_view || reference.truth.vessel_tree_after.points_ras_mm.empty())
    throw std::invalid_argument("the case has no vessel_tree or no bmode: no true vessels in the US view");
}

}  // namespace

std::filesystem::path write_true_vessels_in_view(const CaseReference& reference, const std::filesystem::path& folder) {
  require_tree_and_view(reference);
  return write_true_tree_part(reference, *reference.us_view, [](float v) { return v > 0; },
                              folder / "true_vessels_in_view.json");
}

std::filesystem::path write_true_vessels_shown(const CaseReference& reference, const ScalarVolume& doppler,
                                               const std::filesystem::path& folder) {
  require_tree_and_view(reference);
  const float threshold = automatic_doppler_threshold(doppler);
  return write_true_tree_part(reference, doppler, [threshold](float v) { return v >= threshold; },
                              folder / "true_vessels_shown.json");
}

CaseScore score_case(const CaseReference& reference, const VectorVolume& field_mm) {
  CaseScore score{score_field(reference.truth, field_mm), std::nullopt, std::nullopt};
  if (const auto& t = reference.true_field) {
    score.dense = score_dense_field(t->field_mm, t->labels, t->brain_labels, field_mm);
  }
  if (reference.us_view) score.vessel_tree_in_view = score_tree_in_view(reference.truth, *reference.us_view, field_mm);
  return score;
}

SkeletonMatch score_us_vessels(const CaseManifest& manifest, const ScalarVolume& doppler, const ScalarVolume& bmode,
                               const Parameters& parameters) {
  CaseTruth truth;
  read_vessel_tree_json(manifest.path("vessel_tree"), &truth);
  const VoxelGrid grid(bmode);
  const auto in_sweep = [&](const Eigen::Vector3d& p) {
    const auto v = sample_trilinear(bmode, grid, p);
    return v && *v > 0;
  };
  const UsExtraction us = extract_us_data(doppler, bmode, parameters);
  return match_skeleton(truth.vessel_tree_after, us.vessels, in_sweep, kSkeletonToleranceMm);
}

nlohmann::json score_json(const CaseScore& s) {
  nlohmann::json j = {{"vessel_before_mm", s.landmarks.vessel.before.mean_mm},
                      {"vessel_after_mm", s.landmarks.vessel.after.mean_mm},
                      {"vessel_corrected_percent", s.landmarks.vessel.percent_shift_corrected},
                      {"tumor_before_mm", s.landmarks.tumor.before.mean_mm},
                      {"tumor_after_mm", s.landmarks.tumor.after.mean_mm},
                      {"tumor_corrected_percent", s.landmarks.tumor.percent_shift_corrected},
                      {"structure_after_mm", s.landmarks.structure_after.stats.mean_mm}};
  if (s.dense) {
    j["field_before_mm"] = s.dense->before_mean_mm;
    j["field_after_mm"] = s.dense->after_mean_mm;
  }
  if (const auto& v = s.vessel_tree_in_view) {
    j["vessel_view_nodes"] = v->before.count;
    j["vessel_view_before_mm"] = v->before.mean_mm;
    j["vessel_view_after_mm"] = v->after.mean_mm;
    j["vessel_view_corrected_percent"] = v->percent_shift_corrected;
  }
  return j;
}

RegistrationOutput read_registration_output(const std::filesystem::path& folder) {
  const std::filesystem::path provenance_path = folder / "provenance.json";
  std::ifstream in(provenance_path);
  if (!in) throw std::runtime_error("no provenance '" + provenance_path.string() + "'");
  RegistrationOutput out;
  out.provenance = nlohmann::json::parse(in);
  const ComponentFrame frame = parse_component_frame(
      out.provenance.at("component_frames").at("displacement_field.nii").get<std::string>(), provenance_path.string());
  out.field_mm = read_vector_volume((folder / "displacement_field.nii").string(), frame);
  return out;
}

}  // namespace brainshift::cli
