// ImageGrid: the geometry of an image's voxel grid given by its index-to-RAS matrix
// (core/volume.h) for the extraction code: spacing,
// the RAS position of an index and the inverse, and the 26-neighbourhood with its edge
// lengths in mm. Plain C++ (no ITK, no Eigen), shared by the skeleton, MRA, Doppler and
// footprint code. The grid must be orthogonal (as every ITK image is): X_ras_ijk's upper
// 3x3 block = rotation * diag(spacing). (intraop/voxel_grid.h's VoxelGrid is the image
// update's grid, with Eigen matrices and any affine X_ras_ijk; a different class.)
#pragma once

#include "core/volume.h"

#include <array>
#include <cstdint>
#include <string>

namespace brainshift {

class ImageGrid {
 public:
  // Throws std::invalid_argument naming `what` for a size < 2 along an axis (a 2D or
  // empty volume), a zero or non-finite spacing, or a sheared or singular matrix.
  ImageGrid(const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X_ras_ijk,
            const std::string& what);
  template <typename T>
  ImageGrid(const Volume<T>& v, const std::string& what) : ImageGrid(v.size, v.X_ras_ijk, what) {
    check_voxel_count(v.voxels.size(), what);
  }

  const std::array<std::int64_t, 3>& size() const { return size_; }
  std::int64_t voxel_count() const { return size_[0] * size_[1] * size_[2]; }
  const std::array<double, 3>& spacing_mm() const { return spacing_mm_; }
  double min_spacing_mm() const;
  double voxel_volume_mm3() const { return spacing_mm_[0] * spacing_mm_[1] * spacing_mm_[2]; }

  std::int64_t linear(std::int64_t i, std::int64_t j, std::int64_t k) const { return i + size_[0] * (j + size_[1] * k); }
  std::array<std::int64_t, 3> ijk(std::int64_t linear) const;
  bool contains(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return i >= 0 && j >= 0 && k >= 0 && i < size_[0] && j < size_[1] && k < size_[2];
  }
  std::array<double, 3> ras(std::int64_t linear) const;  // voxel centre, mm
  std::array<double, 3> continuous_index(const std::array<double, 3>& p_ras) const;

  // The 26 neighbour offsets (di, dj, dk) and the distance in mm each one spans.
  struct Offset {
    int di, dj, dk;
    double length_mm;
  };
  const std::array<Offset, 26>& neighbours() const { return neighbours_; }

 private:
  void check_voxel_count(std::size_t count, const std::string& what) const;
  std::array<std::int64_t, 3> size_;
  std::array<double, 16> X_ras_ijk_;
  std::array<double, 9> X_ijk_ras_;  // inverse of the upper 3x3 block, row-major
  std::array<double, 3> spacing_mm_;
  std::array<Offset, 26> neighbours_;
};

double distance_mm(const std::array<double, 3>& a, const std::array<double, 3>& b);

}  // namespace brainshift
