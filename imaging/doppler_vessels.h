// Intraoperative vessel centrelines from a reconstructed Doppler US volume (Morin et al.
// 2017 §5.2.1): threshold, then the skeleton of §5.1.5 (imaging/vessel_skeleton.h).
//
// The paper leaves the threshold to an operator; an operator threshold still overrides,
// but by default it is chosen automatically: Otsu's threshold (imaging/intensity_threshold.h)
// on the voxels > 0 only. Zero is what a reconstruction writes outside the swept region and
// where no flow was seen, so the nonzero voxels are flow plus noise, the two classes Otsu
// separates; counting the zeros would pull the threshold into the noise.
// Vessel voxels: value >= threshold. With options.refinement, the centrelines then move
// between voxel centres to the Doppler signal's centroid across each branch
// (imaging/centreline_refinement.h). Output in patient RAS mm with radii (mm).
#pragma once

#include "core/skeleton_graph.h"
#include "core/volume.h"
#include "imaging/centreline_refinement.h"
#include "imaging/vessel_skeleton.h"

#include <cstdint>
#include <optional>

namespace brainshift {

struct DopplerExtractionOptions {
  std::optional<float> threshold;  // operator threshold, Doppler units; empty: automatic (Otsu)
  SkeletonParameters skeleton;
  std::optional<CentrelineRefinementParameters> refinement = CentrelineRefinementParameters{};  // nullopt: off
};

struct DopplerExtractionReport {
  float threshold = 0;              // the threshold used
  bool automatic = true;            // true: Otsu; false: the operator's
  std::int64_t nonzero_voxels = 0;  // voxels > 0
  std::int64_t mask_voxels = 0;     // voxels >= threshold
  int components_found = 0;         // 26-connected components of the mask
  int components_kept = 0;          // ... that gave a skeleton
  int branches = 0;
  int junctions = 0;
  int ends = 0;
  CentrelineRefinementReport refinement;  // points moved and their mean move
};

// The automatic threshold above (Otsu on the voxels > 0; their one value when all are
// equal). Throws std::invalid_argument on a malformed volume, a non-finite voxel or no
// voxel > 0.
float automatic_doppler_threshold(const ScalarVolume& doppler);

// Throws std::invalid_argument on a malformed volume, a non-finite voxel or threshold, or
// a volume with no voxel > 0 (empty acquisition); std::runtime_error when no voxel reaches
// the threshold, or no component gives a skeleton branch (the message gives the threshold
// and the counts).
SkeletonGraph extract_doppler_vessels(const ScalarVolume& doppler, const DopplerExtractionOptions& options = {},
                                      DopplerExtractionReport* report = nullptr);

}  // namespace brainshift
