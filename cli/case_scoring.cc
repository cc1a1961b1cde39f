#include "cli/case_scoring.h"

#include "imaging/image_io.h"

namespace brainshift::cli {

std::optional<TrueField> read_true_field(const CaseManifest& manifest, const Parameters& parameters) {
  if (!manifest.files.count("true_displacement")) return std::nullopt;
  const ComponentFrame frame =
      parse_component_frame(manifest.component_frame("true_displacement"), manifest.folder + "/case.json");
  return TrueField{read_vector_volume(manifest.path("true_displacement"), frame),
                   read_label_volume(manifest.path("labels")),
                   {parameters.labels.brain, parameters.labels.tumor}};
}

CaseScore score_case(const CaseTruth& truth, const std::optional<TrueField>& true_field, const VectorVolume& field_mm) {
  CaseScore score{score_field(truth, field_mm), std::nullopt};
  if (true_field) {
    score.dense = score_dense_field(true_field->field_mm, true_field->labels, true_field->brain_labels, field_mm);
  }
  return score;
}

}  // namespace brainshift::cli
