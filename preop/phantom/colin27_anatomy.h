// The `colin27` phantom's anatomy: labels derived from the Colin27 T1 template
// (Debian mricron-data: ch2bet.nii.gz, skull-stripped, 181 x 217 x 181, 1 mm, MNI space,
// RAS x = 0 the mid-sagittal plane) and the AAL atlas on the same grid (aal.nii.gz,
// cerebellum = AAL 91-116, Cerebelum_* and Vermis_*). Rules, in this order:
//   brain       T1 > 0 (the skull-stripped mask);
//   cerebellum  brain voxels with AAL label in [91, 116];
//   brainstem   brain voxels not cerebellum inside the MNI box |x| <= 16, -45 <= y <= -5,
//               z <= -8 mm (pons and medulla; the mask ends at the medulla: its base);
//   falx        per (y, z) row of the cerebrum, the darkest voxel within 3 mm of x = 0
//               (outside the mask counts as 0), when it is darker than the CSF threshold
//               (an open fissure) and lies above the tentorium level: a one-voxel sheet
//               that stops at the corpus callosum, where the hemispheres join;
//   tentorium   per (x, y) column, the first one or two voxels above the cerebellum top
//               that are not cerebellum, when cerebrum lies within 4 mm above them;
//   CSF threshold  half the median T1 of the brain.
// The pure function takes the volumes in memory (read them with imaging/image_io.h).
#pragma once

#include "preop/phantom/anatomy.h"

#include <string>

namespace brainshift {

// Default template paths of Debian's mricron-data package.
inline const std::string kColin27T1Path = "/usr/share/mricron/templates/ch2bet.nii.gz";
inline const std::string kColin27AalPath = "/usr/share/mricron/templates/aal.nii.gz";

// Throws std::invalid_argument when the two volumes differ in size or geometry or the
// T1 has no brain voxel.
Anatomy make_colin27_anatomy(const ScalarVolume& t1, const LabelVolume& aal);

}  // namespace brainshift
