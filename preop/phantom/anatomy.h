// The preoperative anatomy a phantom case starts from: a T1 volume and its label volume
// (label_numbers.h) on the same grid, in patient RAS mm, plus the few geometric facts the
// later steps need (the mid-sagittal plane, the cerebrum centre, the CSF intensity).
// Produced by ellipsoid_anatomy.h (procedural) or colin27_anatomy.h (the Colin27 template);
// tumor.h then inserts the tumor into it.
#pragma once

#include "core/volume.h"

#include <array>
#include <string>

namespace brainshift {

struct Anatomy {
  std::string name;                       // "ellipsoid" or "colin27"
  ScalarVolume t1;                        // T1 intensities, Colin27 template scale (0-255)
  LabelVolume labels;                     // same grid as t1
  double midline_x_mm = 0;                // the mid-sagittal plane is RAS x = midline_x_mm
  std::array<double, 3> centre_ras_mm{};  // centroid of the cerebrum: origin of the tumor-site rays
  float csf_t1_threshold = 0;             // T1 below this inside the brain is CSF (sulci, ventricles)
};

// Label at the voxel nearest to p_ras (background outside the grid).
std::uint16_t label_at(const LabelVolume& labels, const std::array<double, 3>& p_ras);
// Trilinear T1 value at p_ras (0 outside the grid).
float t1_at(const ScalarVolume& t1, const std::array<double, 3>& p_ras);
// Continuous voxel index of p_ras for an axis-aligned or oblique grid (inverse of X_ras_ijk).
std::array<double, 3> index_of_ras(const std::array<double, 16>& X_ras_ijk, const std::array<double, 3>& p_ras);

}  // namespace brainshift
