// One simulated tracked US acquisition of the deformed brain at the craniotomy (issue 4;
// DESIGN.md §6): a Doppler and a B-mode volume on one oblique probe-aligned grid, the
// size of a reconstructed sweep, with its index-to-RAS matrix X_ras_ijk (RAS mm).
//
// Geometry. w, the grid's k axis, is the probe axis into the brain: the craniotomy's
// inward normal tilted by tilt_deg about a seeded axis orthogonal to it; i (lateral u)
// and j (elevation v) complete a right-handed frame; voxels voxel_mm. The k = 0 plane
// lies standoff_mm above the deformed craniotomy centre. The probe sweeps the deformed
// brain surface: in each column (u, v) the transducer face sits where the column enters
// the deformed brain, and the swept region is |v| <= sweep_mm / 2, depth d below the
// face in [0, depth_mm] and |u| <= width_mm / 2 (1 + fan_widening d / depth_mm).
//
// Doppler: the deformed tree edges (forward map of the true tree), radius + thickening
// (vessels look thicker in US, §7.2.2), Gaussian edge of sd doppler_blur_mm, weaker when
// parallel to the transducer face (Doppler sees flow along the beam), missing segments
// (tree pieces in seeded dropout cells of dropout_cell_mm), false_blob_count false blobs,
// |Gaussian| noise; 0 outside the swept region.
// B-mode: echogenicity of the deformed anatomy (the exact backward map of the ground
// truth, so structures sit where the brain now is): tissue by label, interfaces bright
// (T1 gradient), CSF dark, times speckle attached to the tissue (a Rayleigh lattice in
// the rest frame, so it deforms with the brain), attenuated with depth; the probe
// footprint, a bright layer footprint_mm thick at the transducer face; >= 1 inside the
// swept region and exactly 0 outside it.
#pragma once

#include "core/skeleton_graph.h"
#include "preop/phantom/anatomy.h"
#include "preop/phantom/ground_truth_simulation.h"
#include "preop/phantom/landmarks.h"

#include <cstdint>

namespace brainshift {

struct UltrasoundOptions {
  double voxel_mm = 0.4;       // in [0.1, 2]
  double width_mm = 38;        // lateral extent of the face
  double sweep_mm = 34;        // elevation extent
  double depth_mm = 50;        // imaging depth below the face
  double fan_widening = 0.3;   // relative lateral widening at full depth
  double tilt_deg = 15;        // probe axis against the craniotomy normal
  double standoff_mm = 14;     // grid top above the deformed craniotomy centre
  double vessel_thickening_mm = 0.6;
  double doppler_blur_mm = 0.5;
  double dropout_fraction = 0.15;
  double dropout_cell_mm = 6;
  int false_blob_count = 4;
  float doppler_value = 200;
  float doppler_noise_sd = 6;
  double footprint_mm = 0.8;
  double attenuation_per_mm = 0.012;
  double speckle_cell_mm = 0.3;
};

struct UltrasoundAcquisition {
  ScalarVolume doppler, bmode;          // the same oblique grid
  std::array<double, 3> probe_axis{};   // w, unit RAS, into the brain
  PointList footprint_ras_mm;           // transducer-face voxel centres, one per face column
};

// tree: the true vascular tree in its rest position (the forward map deforms it).
// Throws std::invalid_argument on options out of range, std::runtime_error when the
// probe sees no brain.
UltrasoundAcquisition simulate_ultrasound(const Anatomy& anatomy, const GroundTruth& truth, const SkeletonGraph& tree,
                                          const UltrasoundOptions& options, std::uint64_t seed);

}  // namespace brainshift
