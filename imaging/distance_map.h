// Distance from boundary (DBF, Wan et al. 2002; Morin et al. 2017 §5.1.5) of a binary mask,
// on ITK's exact Euclidean distance transform (Maurer et al. 2003).
//
// For a voxel inside the mask (value != 0): the distance in mm from its centre to the
// centre of the nearest background voxel (value 0), honouring anisotropic spacing; 0 for
// background voxels. Inside voxels next to the background therefore get one spacing, and
// the radius of the vessel ball centred on a voxel is about DBF - spacing / 2 (the surface
// lies halfway between the last inside and the first outside voxel centre). Space beyond
// the volume is not background: a vessel cut by the field of view keeps its depth there.
// Values are rounded to 1e-4 mm: ITK's result for one voxel varies by ~4e-6 mm with the
// size and placement of the image (measured: padding a mask moved 328 of its voxels), and
// the skeleton's minimum-cost paths must not depend on where a volume was cut.
#pragma once

#include "core/volume.h"

#include <cstdint>

namespace brainshift {

// Throws std::invalid_argument when the mask has no background voxel (the distance is
// then undefined) or is not a valid 3D volume.
ScalarVolume distance_from_boundary_mm(const Volume<std::uint8_t>& mask);

}  // namespace brainshift
