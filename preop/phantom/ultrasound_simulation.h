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
// Doppler, an intraoperative power Doppler: the deformed tree edges (forward map of the
// true tree) that survive three losses, drawn with radius + vessel_thickening_mm
// (blooming: vessels look thicker in US, §7.2.2) and a Gaussian edge of sd doppler_blur_mm
// (with 0.6 mm of thickening the product's skeleton of the thinned-out tree put 11-12% of
// its length more than 1.5 mm from a true vessel on colin27 s2 and s3; 0.3 mm: 6-7%):
//  - dropouts: tree pieces in a seeded dropout_fraction of the cells of a lattice of
//    dropout_cell_mm (shadows, gaps between swept frames) are missing;
//  - the wall filter: the Doppler shift of an edge, in units of that of a vessel of
//    flow_reference_radius_mm along the beam, is
//      s = (r / flow_reference_radius_mm) (angle_floor + (1 - angle_floor) |cos theta|) q,
//    mean speed ~ r (Murray's law: flow ~ r^3 through an area ~ r^2), theta the angle to
//    the beam (spectral broadening keeps angle_floor across it), q a seeded pulsatility
//    factor uniform in [1 - flow_variation, 1 + flow_variation] per lattice cell; edges
//    with s < wall_filter_cutoff are filtered out with the tissue clutter, so thin
//    vessels across the beam vanish first;
//  - the edges drawn have the power doppler_value (0.7 + 0.3 min(1, r / 1.5 mm)) times
//    exp(-doppler_attenuation_per_mm depth), depth along the probe axis below the
//    deformed craniotomy centre.
// Artefacts on top, kept as the maximum: flash_count flashes (tissue motion during one
// frame: a disc of radius flash_radius_mm (0.5-1.5 x, seeded) in the plane of constant v
// through a seeded swept voxel, flash_thickness_mm thick, at flash_value times a Rayleigh
// speckle of cell flash_speckle_mm); false_blob_count false blobs (radius 1-2 mm, 0.6
// doppler_value); then |Gaussian| noise of sd doppler_noise_sd; 0 outside the swept
// region.
// B-mode: echogenicity of the deformed anatomy (the exact backward map of the ground
// truth, so structures sit where the brain now is): tissue by label, interfaces bright
// (T1 gradient), CSF dark, times speckle attached to the tissue (a Rayleigh lattice in
// the rest frame, so it deforms with the brain), attenuated with depth; the probe
// footprint, a bright layer footprint_mm thick at the transducer face; >= 1 inside the
// swept region and exactly 0 outside it.
//
// The per-voxel model is ultrasound_rendering.h's, on any probe-aligned grid; this
// acquisition is that renderer on the grid above, freehand_sweep.h a sweep of 2D frames.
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
  double vessel_thickening_mm = 0.3;
  double doppler_blur_mm = 0.5;
  double dropout_fraction = 0.15;          // in [0, 1)
  double dropout_cell_mm = 6;              // > 0
  double flow_reference_radius_mm = 1.0;   // > 0
  double angle_floor = 0.4;                // in [0, 1]
  double flow_variation = 0.5;             // in [0, 1)
  double wall_filter_cutoff = 0.4;         // >= 0, in units of the reference shift
  double doppler_attenuation_per_mm = 0.012;  // >= 0
  int flash_count = 2;                     // >= 0
  double flash_radius_mm = 8;              // > 0
  double flash_thickness_mm = 0.8;         // > 0
  float flash_value = 30;
  double flash_speckle_mm = 0.6;           // > 0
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

// Throws std::invalid_argument naming every option out of range.
void validate_ultrasound_options(const UltrasoundOptions& options);

// tree: the true vascular tree in its rest position (the forward map deforms it).
// Throws std::invalid_argument on options out of range, std::runtime_error when the
// probe sees no brain.
UltrasoundAcquisition simulate_ultrasound(const Anatomy& anatomy, const GroundTruth& truth, const SkeletonGraph& tree,
                                          const UltrasoundOptions& options, std::uint64_t seed);

}  // namespace brainshift
