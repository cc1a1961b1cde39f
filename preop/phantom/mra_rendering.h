// A time-of-flight MRA volume rendered from the true vascular tree (the input of MRA
// vessel extraction, §5.1.4-5.1.5), on the anatomy's MRI grid, RAS mm, intensities on a
// 0-255 scale. Flowing blood is bright, stationary tissue suppressed:
//   background  brain tissue background_brain, CSF (T1 below the CSF threshold)
//               background_csf, outside the brain 0;
//   vessels     per tree edge a capsule of the edges' mean radius r (mm) at the flow
//               brightness b(r) = vessel_min + (vessel_max - vessel_min) clamp((r - 0.5) / 1.5,
//               0, 1): time-of-flight signal grows with inflow, and by Murray's law the mean
//               speed grows with r, so thin vessels are darker; vessel_min stays well above
//               background_brain, since a 0.5 mm-radius pial artery is still bright on TOF.
//               Partial volume: a voxel a fraction f of whose cell the vessels cover
//               (tube_painter.h: PartialVolumeTubes, 64 samples per voxel) takes
//               background (1 - f) + b f. At 1 mm voxels a 0.5 mm-radius vessel covers at
//               most pi/4 of a voxel (axis through the voxel centre) and pi/16 of each of
//               four (axis on a voxel edge): its contrast falls below that of a vessel that
//               fills whole voxels (tests/phantom/mra_contrast_test.cc);
//   other bright structures, so that extraction is not a plain threshold:
//               the scalp fat, a shell scalp_inner_mm..scalp_outer_mm outside the brain
//               surface at scalp_value (bright on TOF; beyond the subarachnoid space and
//               meninges, about 2 mm, and the calvarium, 5-7 mm, both dark on TOF, so from
//               8 mm out); the superior sagittal sinus, a tube of radius 3 mm
//               along the midline 4 mm above the brain's top surface at sinus_value;
//               blob_count seeded bright blobs (flow artefacts, choroid plexus), radius
//               1-2.5 mm, in the brain within 40 mm of the tumor; both by the same partial
//               volume as the vessels;
//   noise       Gaussian, sd noise_sd, on every voxel with signal, clamped at 0.
#pragma once

#include "core/skeleton_graph.h"
#include "preop/phantom/anatomy.h"
#include "preop/phantom/tumor.h"

#include <cstdint>

namespace brainshift {

struct MraOptions {
  float background_brain = 60, background_csf = 35;
  float vessel_min = 170, vessel_max = 240;
  float scalp_value = 150;
  double scalp_inner_mm = 8, scalp_outer_mm = 12;  // city-block distance outside the brain
  float sinus_value = 210;
  int blob_count = 6;
  float blob_value = 180;
  float noise_sd = 8;
};

// Flow brightness of a vessel of this radius before partial volume.
float flow_brightness(const MraOptions& options, double radius_mm);

ScalarVolume render_mra(const Anatomy& anatomy, const Tumor& tumor, const SkeletonGraph& tree, const MraOptions& options,
                        std::uint64_t seed);

}  // namespace brainshift
