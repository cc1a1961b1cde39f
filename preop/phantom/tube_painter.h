// Drawing tubes into a volume of any orientation (axis-aligned MRI grid or oblique US
// grid): the shared kernel of the MRA and Doppler renderings. A tube is a segment
// [a, b] (RAS mm) of radius r (a capsule: the points within r of the segment).
//
// paint_tube (Doppler): each voxel centre at distance d from the segment gets
//   value * exp(-max(0, d - r)^2 / (2 blur^2))                               (blurred edge)
// kept as the maximum over tubes (vessels overlap, they do not add up).
//
// PartialVolumeTubes (MRA): the fraction of each voxel's cell that the union of the tubes
// covers, the partial volume of a real voxel. The cell of voxel (i, j, k) is the index box
// [i - 1/2, i + 1/2] x [j - 1/2, j + 1/2] x [k - 1/2, k + 1/2]; it holds 4 x 4 x 4 = 64
// sample points at index offsets (s + 1/2) / 4 - 1/2, s = 0..3, and
//   f = (samples within r of some tube's segment) / 64,
// the union over tubes (a chain of short segments covers a voxel once, not once per
// segment). Sampling error: a disc of radius 0.5 voxel centred in the cell gives
// f = 12/16 = 0.75 against the exact pi/4 = 0.785 (tested). Blending a voxel of background
// b: b (1 - f) + value f, value the largest of the tubes covering the voxel.
// Voxels are visited only in the segment's index-space bounding box.
#pragma once

#include "core/volume.h"

#include <array>
#include <cstdint>
#include <unordered_map>

namespace brainshift {

struct TubeStyle {
  double radius_mm = 1;
  float value = 1;
  double blur_mm = 0.5;  // sd of the Gaussian edge, mm; > 0
};

// Throws std::invalid_argument on a blur_mm <= 0.
void paint_tube(ScalarVolume& volume, const std::array<double, 3>& a_ras, const std::array<double, 3>& b_ras,
                const TubeStyle& style);

class PartialVolumeTubes {
 public:
  PartialVolumeTubes(const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X_ras_ijk);

  // Covers the samples within radius_mm (> 0) of [a_ras, b_ras] with a tube of this value.
  void add(const std::array<double, 3>& a_ras, const std::array<double, 3>& b_ras, double radius_mm, float value);

  // f of voxel (i, j, k), in [0, 1].
  double fraction(std::int64_t i, std::int64_t j, std::int64_t k) const;

  // volume (this grid) <- volume (1 - f) + value f on every covered voxel.
  void blend_into(ScalarVolume& volume) const;

 private:
  struct Cover {
    std::uint64_t samples = 0;  // bit s of the 64 samples (s = si + 4 sj + 16 sk)
    float value = 0;
  };
  std::array<std::int64_t, 3> size_;
  std::array<double, 16> X_ras_ijk_;
  std::array<std::array<double, 3>, 64> sample_offset_ras_mm_;  // RAS offset of each sample from its voxel centre
  double half_diagonal_mm_ = 0;                                 // largest |offset| of a sample
  std::unordered_map<std::int64_t, Cover> covers_;              // by linear voxel index
};

// Smallest voxel size (mm) of a grid: the shortest column of X_ras_ijk's 3x3 block.
double smallest_voxel_mm(const std::array<double, 16>& X_ras_ijk);

}  // namespace brainshift
