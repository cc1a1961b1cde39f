// What one registration produces (§6.3; DESIGN.md §4 "Displacement fields"), in memory
// and as files:
//   forward field   u(x), RAS mm: x + u(x) is the intraop position of the preop point x, on
//                   a grid of intraop.field_spacing_mm over the MRI box (2 mm; 0: the MRI
//                   grid itself), extended 2 voxels beyond the model so that it samples
//                   trilinearly at the brain's surface (image_update.h, extend_outside),
//                   0 beyond that;
//   grid transform  the backward offset X(y) - y on the MRI grid: what 3D Slicer stores
//                   for a transform (its "FromParent", ITK's resampling convention), so a
//                   preop volume or markup placed under it shows at its intraop place;
//   warped volumes  the MRI (trilinear) and label map (nearest), and any other preop
//                   volume named, through the exact backward map (intraop/image_update.h);
//                   where the brain has left, intraop.background_value (labels: 0);
//   models          the deformed FE mesh, brain surface, MRA vessels and tumor surface.
// Files (in a folder, written under a temporary name and moved in place only when all are
// written, so a failed run leaves no partial output):
//   displacement_field.nii   forward u, 3 x float, components in LPS as ITK writes them
//   grid_transform.nii       backward offsets, LPS components: load in Slicer as a transform
//   warped_mri.nii, warped_labels.nii, warped_<name>.nii
//   deformed_mesh.vtu, deformed_surface.vtp, deformed_vessels.vtp, deformed_tumor.vtp
//   us_vessels.vtp (the US skeleton extracted), us_vessel_points.vtp (the points its Phi rows
//   pull: decimated and centred on the Doppler mask, point array one_sided_across_edge 1 where
//   the sweep's edge cuts the vessel), us_footprint.vtp (footprint samples, points)
// Uncompressed NIfTI: writing the 7 M-voxel fields compressed takes seconds, raw takes
// tenths (intraop time is the target). Positions in patient RAS mm.
#pragma once

#include "core/collision_models.h"
#include "core/geometry.h"
#include "core/volume.h"
#include "intraop/intraop_registration.h"
#include "intraop/us_extraction.h"
#include "preop/model_bundle.h"

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace brainshift {

struct IntraopOutputs {
  VectorVolume forward_displacement_mm;   // RAS components, on the field grid (see above)
  VectorVolume grid_transform_offset_mm;  // X(y) - y, RAS components, on the MRI grid
  ScalarVolume warped_mri;
  LabelVolume warped_labels;
  std::vector<std::pair<std::string, ScalarVolume>> warped_extra;  // name -> volume on its own grid
  Positions node_positions_mm;    // deformed FE nodes
  Positions surface_vertices_mm;  // deformed collision surface (triangles: the bundle's)
  Positions vessel_points_mm;     // deformed MRA skeleton (edges: the bundle's)
  Positions tumor_vertices_mm;    // deformed tumor surface
  Triangles tumor_triangles;
  SkeletonGraph us_vessels;         // the US skeleton extracted (intraop frame)
  Positions us_vessel_points_mm;    // the decimated, centred US vessel points of the Phi rows (intraop
                                    // frame, as measured: before any pre-alignment)
  std::vector<double> us_vessel_points_one_sided;  // per point: 1 cut by the sweep's edge, else 0
  Positions us_footprint_mm;
  std::int64_t vacated_voxels = 0;  // MRI voxels the brain has left
  std::vector<TimedStage> stages;   // "field", "warp"
};

// The tumor's boundary: faces of tumor tets not shared with another tumor tet, outward,
// re-indexed onto the tumor's own vertices (taken from `positions`).
void tumor_surface(const TetMesh& mesh, const Positions& positions, Positions* vertices_mm, Triangles* triangles);

// extra: other preop volumes to warp (each on its own grid), named for the output files.
IntraopOutputs compute_intraop_outputs(const ModelBundle& bundle, const UsExtraction& extraction,
                                       const IntraopResult& result, const Parameters& parameters,
                                       const std::vector<std::pair<std::string, ScalarVolume>>& extra = {});

// Writes the files above into `folder` (created if needed; files of the same names are
// replaced), then provenance.json from `provenance_json(seconds spent writing the others)`.
// Throws std::runtime_error naming the file that could not be written; then nothing of
// this run is left in `folder`.
void write_intraop_outputs(const std::string& folder, const ModelBundle& bundle, const IntraopOutputs& outputs,
                           const std::function<std::string(double write_seconds)>& provenance_json);

}  // namespace brainshift
