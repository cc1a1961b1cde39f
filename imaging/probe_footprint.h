// Probe footprint point set from a reconstructed B-mode US volume (Morin et al. 2017
// §5.2.2): the transducer face, used by the engine as the beta contacts (§6.2.3) and by
// the craniotomy ICP (§5.2.4).
//
//  1. Boundary: voxels > 0 (the reconstruction writes 0 outside the swept region) with a
//     6-neighbour that is 0 or outside the volume.
//  2. Which face: with options.probe_origin_ras_mm (e.g. the tracked probe position during
//     the sweep, any point on the probe side) only boundary voxels facing it are
//     candidates: those whose outward normal, the sum of the RAS unit steps towards their
//     missing 6-neighbours, has a positive dot product with (origin - voxel). Without it
//     every boundary voxel is a candidate, and the choice is left to the brightness and
//     size of steps 3-5 (the paper's rule): the face is bright (near-field reverberation
//     under the transducer) and the largest bright patch of the boundary.
//  3. Threshold: candidates >= threshold; by default Otsu's threshold on the candidates'
//     intensities (imaging/intensity_threshold.h); an operator threshold overrides.
//  4. Sampling: the bright candidates' centres thinned to >= sample_spacing_mm apart
//     (core/point_decimation.h, scan order).
//  5. Graph: samples closer than join_distance_mm joined (k-d tree radius search,
//     core/spatial_search.h); the largest connected component is the footprint (ties:
//     the component holding the lowest sample index).
// The face normal is the footprint's least-squares plane normal, oriented from the
// footprint into the swept region (towards the centroid of the voxels > 0): the beam
// direction. Output in patient RAS mm; decimate to the engine's 1 point / 10 mm
// (§5.2.3) with decimate_points. Deterministic.
#pragma once

#include "core/volume.h"

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace brainshift {

struct FootprintOptions {
  std::optional<float> threshold;                          // operator threshold; empty: Otsu
  std::optional<std::array<double, 3>> probe_origin_ras_mm;  // probe side, patient RAS mm
  double sample_spacing_mm = 1.0;                          // step 4, mm; > 0
  double join_distance_mm = 2.5;                           // step 5, mm; > sample_spacing_mm
};

struct FootprintResult {
  std::vector<std::array<double, 3>> points_ras_mm;  // #F footprint samples, patient RAS mm
  std::array<double, 3> beam_direction_ras{};       // unit face normal into the swept region
  float threshold = 0;                               // the threshold used
  bool automatic = true;                             // Otsu (true) or the operator's
  std::int64_t boundary_voxels = 0;                  // step 1
  std::int64_t candidate_voxels = 0;                 // step 2
  std::int64_t bright_voxels = 0;                    // step 3
  int samples = 0;                                   // step 4
  int components = 0;                                // step 5
};

// Throws std::invalid_argument on a malformed volume, a non-finite voxel, threshold or
// origin, bad spacings, or a volume with no voxel > 0; std::runtime_error when no
// footprint is found (no candidate, none above the threshold, or a largest component of
// fewer than 3 samples; the message gives the counts and the threshold).
FootprintResult extract_probe_footprint(const ScalarVolume& bmode, const FootprintOptions& options = {});

}  // namespace brainshift
