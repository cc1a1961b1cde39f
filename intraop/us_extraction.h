// Intraoperative data from one tracked US acquisition (Morin et al. 2017 §5.2.1-5.2.3):
//   vessels    Doppler threshold (intraop.doppler_threshold, 0 = automatic) -> skeleton
//              (imaging/doppler_vessels.h), decimated to 1 point / constraints.vessel_decimation_mm
//   footprint  B-mode boundary, threshold (intraop.bmode_threshold, 0 = automatic), graph,
//              largest component (imaging/probe_footprint.h), decimated to 1 point /
//              constraints.footprint_decimation_mm
//   edge       the Doppler vessel points whose cross-section the sweep's edge cuts, marked
//              with the edge's normal (imaging/sweep_edge.h; intraop.doppler_edge_one_sided,
//              intraop.doppler_edge_margin_mm); a given skeleton is not marked
//   centring   the Doppler points moved to the middle of their mask, the marked ones along
//              the edge only (imaging/doppler_mask_centring.h; intraop.doppler_mask_centring_radius_mm,
//              intraop.doppler_edge_centring_radius_mm, 0 = off); a given skeleton is not moved
// Both volumes carry their own index-to-RAS matrix (the tracked probe pose composed in).
// Positions in patient RAS mm.
#pragma once

#include "core/parameters.h"
#include "core/skeleton_graph.h"
#include "core/volume.h"
#include "intraop/intraop_registration.h"

#include <optional>
#include <string>
#include <vector>

namespace brainshift {

struct UsExtraction {
  UsData data;
  SkeletonGraph vessels;          // the full US skeleton (before decimation), with radii
  float doppler_threshold = 0;    // used; automatic unless intraop.doppler_threshold > 0
  float bmode_threshold = 0;
  bool doppler_automatic = true, bmode_automatic = true;
  std::vector<TimedStage> stages;  // "vessels", "footprint", "decimation", "sweep edge" (Doppler only)
};

// probe_origin_ras_mm: any point on the probe side of the B-mode volume, if known (it
// picks the transducer face). Without it, intraop.probe_face = 1 takes the point one voxel
// above the centre of the grid's k = 0 face (the transducer side of a probe-aligned
// reconstruction); 0 leaves the choice to the brightest large boundary patch.
// Errors are those of the extraction functions, prefixed with the volume's role.
UsExtraction extract_us_data(const ScalarVolume& doppler, const ScalarVolume& bmode, const Parameters& parameters,
                             const std::optional<std::array<double, 3>>& probe_origin_ras_mm = std::nullopt);

// The same with the US vessel centrelines given (a user's own extraction, or the §7.2.2
// noise model applied to a phantom's true skeleton) instead of extracted from Doppler.
UsExtraction extract_us_data(const SkeletonGraph& us_vessels, const ScalarVolume& bmode, const Parameters& parameters,
                             const std::optional<std::array<double, 3>>& probe_origin_ras_mm = std::nullopt);

}  // namespace brainshift
