// A time-of-flight MRA volume rendered from the true vascular tree (the input of MRA
// vessel extraction, §5.1.4-5.1.5), on the anatomy's MRI grid, RAS mm, intensities on a
// 0-255 scale. Flowing blood is bright, stationary tissue suppressed:
//   background  brain tissue background_brain, CSF (T1 below the CSF threshold)
//               background_csf, outside the brain 0;
//   vessels     per tree edge a cylinder of the edges' mean radius r, intensity
//               vessel_min + (vessel_max - vessel_min) (r - 0.5) / 1.5 (bigger vessels
//               carry faster flow), by partial volume: coverage clamp((r + h/2 - d) / h, 0,
//               1) at distance d from the axis, h the voxel size;
//   other bright structures, so that extraction is not a plain threshold:
//               the scalp fat, a shell scalp_inner_mm..scalp_outer_mm outside the brain
//               surface at scalp_value (bright on TOF, and at the craniotomy right next to
//               the cortical vessels); the superior sagittal sinus, a tube of radius 3 mm
//               along the midline 4 mm above the brain's top surface at sinus_value;
//               blob_count seeded bright blobs (flow artefacts, choroid plexus), radius
//               1-2.5 mm, in the brain within 40 mm of the tumor;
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
  double scalp_inner_mm = 3, scalp_outer_mm = 7;
  float sinus_value = 210;
  int blob_count = 6;
  float blob_value = 180;
  float noise_sd = 8;
};

ScalarVolume render_mra(const Anatomy& anatomy, const Tumor& tumor, const SkeletonGraph& tree, const MraOptions& options,
                        std::uint64_t seed);

}  // namespace brainshift
