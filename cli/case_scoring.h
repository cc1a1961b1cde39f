// One field scored on one validation case, by the same path for `evaluate` and
// `validate`: the landmarks (intraop/ground_truth.h: Tables 1, 5, 6) and, when the case
// has a true field, the dense score over the brain and tumor voxels, the truth read in
// the component frame its case.json states (preop/case_manifest.h).
#pragma once

#include "core/parameters.h"
#include "core/volume.h"
#include "intraop/ground_truth.h"
#include "preop/case_manifest.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <optional>
#include <vector>

namespace brainshift::cli {

struct TrueField {
  VectorVolume field_mm;  // RAS components
  LabelVolume labels;
  std::vector<int> brain_labels;  // labels.brain and labels.tumor of the parameters
};

// The case's true_displacement in its stated component frame, with its labels; nullopt
// when the case has none. Throws what the manifest and the readers throw (a vector file
// without a component frame, a missing labels role).
std::optional<TrueField> read_true_field(const CaseManifest& manifest, const Parameters& parameters);

// What a case's fields are scored against: its landmarks and true vessel tree, its true
// field when it has one, and the US view: the case's own B-mode, whichever volumes a
// method registered (a reconstructed sweep's included), so that every method of a case is
// scored on the same tree nodes.
struct CaseReference {
  CaseTruth truth;
  std::optional<TrueField> true_field;
  std::optional<ScalarVolume> us_view;  // nullopt when the case has no vessel_tree or no bmode
};

// Throws what read_true_field and the ground-truth readers throw.
CaseReference read_case_reference(const CaseManifest& manifest, const Parameters& parameters);

// The case's true deformed vessel tree (vessel_tree, points_after) inside its US view,
// written for `register --us-vessels` as FOLDER/true_vessels_in_view.json, whose path it
// returns: the ceiling rows of validate and ablate, what a perfect Doppler extraction would
// give from that view. Throws std::invalid_argument when the case has no vessel tree or no
// B-mode, std::runtime_error when the file cannot be written.
std::filesystem::path write_true_vessels_in_view(const CaseReference& reference, const std::filesystem::path& folder);

// The same tree where the case's Doppler shows it: the nodes whose nearest Doppler voxel
// reaches the automatic threshold (imaging/doppler_vessels.h), as
// FOLDER/true_vessels_shown.json. A second, lower ceiling: a perfect extraction of what
// the Doppler holds, without the vessels that dropouts and the wall filter took out.
// Throws as above, and what automatic_doppler_threshold throws.
std::filesystem::path write_true_vessels_shown(const CaseReference& reference, const ScalarVolume& doppler,
                                               const std::filesystem::path& folder);

struct CaseScore {
  FieldScore landmarks;
  std::optional<DenseFieldScore> dense;
  std::optional<LandmarkComparison> vessel_tree_in_view;  // ground_truth.h: score_tree_in_view
};

CaseScore score_case(const CaseReference& reference, const VectorVolume& field_mm);

// The figures of a score as JSON: vessel_/tumor_ before_mm, after_mm, corrected_percent,
// structure_after_mm, field_before_mm / field_after_mm when it has a dense part, and
// vessel_view_nodes, vessel_view_before_mm / _after_mm / _corrected_percent when it has a
// tree-in-view part.
nlohmann::json score_json(const CaseScore& score);

// The vessels the product's extraction (intraop/us_extraction.h) finds in a Doppler and
// B-mode pair, against the case's true deformed tree (vessel_tree, points_after) inside
// the B-mode's swept region (voxels > 0): match_skeleton at 1.5 mm (ground_truth.h). A
// score of the US volumes themselves, whether simulated in 3D or reconstructed from a 2D
// sweep, before any registration.
SkeletonMatch score_us_vessels(const CaseManifest& manifest, const ScalarVolume& doppler, const ScalarVolume& bmode,
                               const Parameters& parameters);
inline constexpr double kSkeletonToleranceMm = 1.5;

// A `register` output folder's forward field (displacement_field.nii), its components read
// in the frame its provenance.json states (intraop/provenance.cc), and that provenance.
struct RegistrationOutput {
  VectorVolume field_mm;      // RAS components
  nlohmann::json provenance;
};
RegistrationOutput read_registration_output(const std::filesystem::path& folder);

}  // namespace brainshift::cli
