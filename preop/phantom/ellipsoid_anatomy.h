// The `ellipsoid` phantom's anatomy: a small procedural brain with the structure of the
// Colin27 case, fast enough for unit tests. RAS mm, centred at the origin, midline x = 0.
//
//   cerebrum    ellipsoid centre (0, 0, 10), radii (66, 82, 54) mm, less the cerebellum
//               and a 3 mm gap around it;
//   cerebellum  ellipsoid centre (0, -48, -30), radii (46, 26, 18) mm;
//   tentorium   the cerebrum voxels of that 3 mm gap above the cerebellum's centre;
//   brainstem   cylinder radius 11 mm around (x, y) = (0, -18), z in [-62, -30] mm;
//   falx        the midline voxel sheet of the cerebrum above z = -10 mm, outside the
//               corpus-callosum ellipse (y/40)^2 + ((z - 12)/22)^2 < 1 of the sagittal plane;
//   T1          white matter 108, grey matter 75 (outer 3 mm), CSF 35 in two lateral
//               ventricles and in sulci (one-voxel grooves 10 mm deep along random great
//               circles), tumor-free; Gaussian noise of sd 3, all seeded.
// Every length scales with `scale`.
#pragma once

#include "preop/phantom/anatomy.h"

#include <cstdint>

namespace brainshift {

struct EllipsoidAnatomyOptions {
  double voxel_mm = 1.5;  // isotropic voxel size, > 0
  double scale = 1.0;     // size factor of the whole brain, > 0
  int sulcus_count = 10;  // random great-circle grooves
};

// Throws std::invalid_argument on a non-positive voxel size or scale.
Anatomy make_ellipsoid_anatomy(const EllipsoidAnatomyOptions& options, std::uint64_t seed);

}  // namespace brainshift
