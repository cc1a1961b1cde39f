// The geometry of a voxel grid (size and index-to-RAS matrix, as in core/volume.h) with
// its inverse, and sampling of volumes at RAS points: trilinear for intensities and
// vector fields, nearest neighbour for labels. Used by the image update (§6.3) and the
// landmark metrics (§7.2, Tables 1, 5).
//
// Sampling domain: a continuous index (i, j, k) = X_ijk_ras * p_ras is inside when every
// component lies in [0, n - 1], the box of the voxel centres; components within
// kIndexSnap (1e-6 voxel) of an integer are snapped to it first, so that round-off in
// a mapping (1e-13 voxel) never turns an exact voxel-centre sample into an
// interpolated or out-of-grid one. Outside that box a sample has no value (nullopt).
#pragma once

#include "core/volume.h"

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace brainshift {

inline constexpr double kIndexSnap = 1e-6;  // voxels

class VoxelGrid {
 public:
  // Throws std::invalid_argument when a size is < 1 or X_ras_ijk is not an invertible
  // affine matrix (last row 0 0 0 1), naming the value.
  VoxelGrid(const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X_ras_ijk);
  template <typename T>
  explicit VoxelGrid(const Volume<T>& volume) : VoxelGrid(volume.size, volume.X_ras_ijk) {}

  const std::array<std::int64_t, 3>& size() const { return size_; }
  std::int64_t voxel_count() const { return size_[0] * size_[1] * size_[2]; }
  const Eigen::Matrix4d& X_ras_ijk() const { return X_ras_ijk_; }
  const Eigen::Matrix4d& X_ijk_ras() const { return X_ijk_ras_; }
  const std::array<double, 16>& X_ras_ijk_row_major() const { return X_ras_ijk_array_; }

  Eigen::Vector3d ras_of_index(const Eigen::Vector3d& ijk) const {
    return X_ras_ijk_.topLeftCorner<3, 3>() * ijk + X_ras_ijk_.topRightCorner<3, 1>();
  }
  Eigen::Vector3d index_of_ras(const Eigen::Vector3d& p_ras) const {
    return X_ijk_ras_.topLeftCorner<3, 3>() * p_ras + X_ijk_ras_.topRightCorner<3, 1>();
  }
  // True when `volume` has this grid's size and the same X_ras_ijk (bit for bit).
  template <typename T>
  bool matches(const Volume<T>& volume) const {
    return volume.size == size_ && volume.X_ras_ijk == X_ras_ijk_array_;
  }

 private:
  std::array<std::int64_t, 3> size_;
  std::array<double, 16> X_ras_ijk_array_;
  Eigen::Matrix4d X_ras_ijk_;
  Eigen::Matrix4d X_ijk_ras_;
};

// A grid over the same box as `grid` (same first voxel centre and axis directions) with
// voxels of spacing_mm along every axis, the last one at or just beyond the box's last
// centre: n' = ceil((n - 1) h / spacing_mm) + 1 per axis, for the grid's spacing h. Throws
// std::invalid_argument for a spacing that is not positive and finite.
VoxelGrid resampled_grid(const VoxelGrid& grid, double spacing_mm);

// Checks that volume.voxels holds size[0] * size[1] * size[2] values; throws
// std::invalid_argument naming `what` and both counts otherwise.
template <typename T>
void check_voxel_count(const Volume<T>& volume, const char* what) {
  if (static_cast<std::int64_t>(volume.voxels.size()) != volume.voxel_count()) {
    throw std::invalid_argument(std::string(what) + " holds " + std::to_string(volume.voxels.size()) +
                                " voxels, its size says " + std::to_string(volume.voxel_count()));
  }
}

// Trilinear interpolation at a continuous index (see the header comment for the domain).
// The volume must hold its voxel_count() values (check_voxel_count).
std::optional<float> sample_trilinear_at_index(const ScalarVolume& volume, const Eigen::Vector3d& ijk);
std::optional<Eigen::Vector3d> sample_trilinear_at_index(const VectorVolume& volume, const Eigen::Vector3d& ijk);
// Nearest voxel centre (a fraction of 0.5 rounds up) at a continuous index.
std::optional<std::uint16_t> sample_nearest_at_index(const LabelVolume& volume, const Eigen::Vector3d& ijk);

// The same at a RAS point (mm).
std::optional<float> sample_trilinear(const ScalarVolume& volume, const VoxelGrid& grid, const Eigen::Vector3d& p_ras);
std::optional<Eigen::Vector3d> sample_trilinear(const VectorVolume& volume, const VoxelGrid& grid,
                                                const Eigen::Vector3d& p_ras);
std::optional<std::uint16_t> sample_nearest(const LabelVolume& volume, const VoxelGrid& grid,
                                            const Eigen::Vector3d& p_ras);

}  // namespace brainshift
