// A voxel volume in patient RAS: the plain type that ITK code (imaging/, preop/) and
// Eigen code (core/) exchange, since the two must never meet in one translation unit
// (DESIGN.md section 3). No Eigen and no ITK in this header.
//
// Layout: voxel (i, j, k) is voxels[i + size[0] * (j + size[1] * k)], i fastest.
// Geometry: X_ras_ijk is the 4x4 index-to-RAS matrix, row-major, in mm:
//   p_ras = X_ras_ijk * (i, j, k, 1)^T. Its upper 3x3 block is direction * spacing.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace brainshift {

template <typename T>
struct Volume {
  std::array<std::int64_t, 3> size{0, 0, 0};  // voxels along i, j, k
  std::array<double, 16> X_ras_ijk{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  std::vector<T> voxels;  // size[0] * size[1] * size[2] values

  std::int64_t voxel_count() const { return size[0] * size[1] * size[2]; }
  std::size_t linear_index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return static_cast<std::size_t>(i + size[0] * (j + size[1] * k));
  }
  T& at(std::int64_t i, std::int64_t j, std::int64_t k) { return voxels[linear_index(i, j, k)]; }
  const T& at(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return voxels[linear_index(i, j, k)];
  }
  // RAS position (mm) of a continuous index.
  std::array<double, 3> ras_of_index(double i, double j, double k) const {
    const auto& X = X_ras_ijk;
    return {X[0] * i + X[1] * j + X[2] * k + X[3], X[4] * i + X[5] * j + X[6] * k + X[7],
            X[8] * i + X[9] * j + X[10] * k + X[11]};
  }
};

using ScalarVolume = Volume<float>;          // MRI, MRA, Doppler, B-mode intensities
using LabelVolume = Volume<std::uint16_t>;   // segmentation labels
using VectorVolume = Volume<std::array<float, 3>>;  // displacement fields, RAS components, mm

// Allocates `size` voxels set to `fill` with geometry X_ras_ijk.
template <typename T>
Volume<T> make_volume(std::array<std::int64_t, 3> size, const std::array<double, 16>& X_ras_ijk,
                      T fill = T{}) {
  Volume<T> v;
  v.size = size;
  v.X_ras_ijk = X_ras_ijk;
  v.voxels.assign(static_cast<std::size_t>(size[0] * size[1] * size[2]), fill);
  return v;
}

}  // namespace brainshift
