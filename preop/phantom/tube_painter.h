// Drawing tubes into a volume of any orientation (axis-aligned MRI grid or oblique US
// grid): the shared kernel of the MRA and Doppler renderings. A tube is a segment
// [a, b] (RAS mm) of radius r; each voxel centre at distance d from the segment gets
//   value * profile(d),  profile = clamp((r + h/2 - d) / h, 0, 1)            (partial volume)
//                        or exp(-max(0, d - r)^2 / (2 blur^2))               (blurred edge)
// with h the smallest voxel size, kept as the maximum over tubes (vessels overlap, they
// do not add up). Voxels are visited only in the segment's index-space bounding box.
#pragma once

#include "core/volume.h"

#include <array>

namespace brainshift {

struct TubeStyle {
  double radius_mm = 1;
  float value = 1;
  double blur_mm = 0;  // 0: partial-volume edge; > 0: Gaussian edge of this sd
};

void paint_tube(ScalarVolume& volume, const std::array<double, 3>& a_ras, const std::array<double, 3>& b_ras,
                const TubeStyle& style);

// Smallest voxel size (mm) of a grid: the shortest column of X_ras_ijk's 3x3 block.
double smallest_voxel_mm(const std::array<double, 16>& X_ras_ijk);

}  // namespace brainshift
