#include "intraop/voxel_grid.h"

#include <Eigen/LU>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

// Snaps a continuous index component to an integer within kIndexSnap; returns false
// outside [0, n - 1]. On success i0 is the lower corner and f in [0, 1) its fraction,
// with i0 + 1 <= n - 1 whenever f > 0.
bool locate(double x, std::int64_t n, std::int64_t* i0, double* f) {
  const double r = std::round(x);
  if (std::abs(x - r) < kIndexSnap) x = r;
  if (!(x >= 0.0) || x > static_cast<double>(n - 1)) return false;  // also rejects NaN
  const double fl = std::floor(x);
  *i0 = static_cast<std::int64_t>(fl);
  *f = x - fl;
  return true;
}

template <typename T, typename Acc, typename Get>
std::optional<Acc> trilinear(const Volume<T>& v, const Eigen::Vector3d& ijk, Acc sum, Get get) {
  std::int64_t c[3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    if (!locate(ijk[a], v.size[a], &c[a], &f[a])) return std::nullopt;
  }
  // Corners with a zero weight are skipped: an exact voxel-centre sample returns the
  // voxel's value bit for bit, and i0 + 1 is only read when its weight is non-zero.
  for (int dk = 0; dk < 2; ++dk) {
    const double wk = dk ? f[2] : 1.0 - f[2];
    if (wk == 0.0) continue;
    for (int dj = 0; dj < 2; ++dj) {
      const double wj = wk * (dj ? f[1] : 1.0 - f[1]);
      if (wj == 0.0) continue;
      for (int di = 0; di < 2; ++di) {
        const double w = wj * (di ? f[0] : 1.0 - f[0]);
        if (w == 0.0) continue;
        sum += w * get(v.at(c[0] + di, c[1] + dj, c[2] + dk));
      }
    }
  }
  return sum;
}

}  // namespace

VoxelGrid::VoxelGrid(const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X_ras_ijk)
    : size_(size), X_ras_ijk_array_(X_ras_ijk) {
  for (int a = 0; a < 3; ++a) {
    if (size[a] < 1) {
      throw std::invalid_argument("voxel grid: size[" + std::to_string(a) + "] = " + std::to_string(size[a]) + " < 1");
    }
  }
  X_ras_ijk_ = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(X_ras_ijk.data());
  if (X_ras_ijk_(3, 0) != 0 || X_ras_ijk_(3, 1) != 0 || X_ras_ijk_(3, 2) != 0 || X_ras_ijk_(3, 3) != 1) {
    std::ostringstream msg;
    msg << "voxel grid: X_ras_ijk last row is (" << X_ras_ijk_.row(3) << "), not (0 0 0 1)";
    throw std::invalid_argument(msg.str());
  }
  const double det = X_ras_ijk_.topLeftCorner<3, 3>().determinant();
  if (!std::isfinite(det) || det == 0.0) {
    throw std::invalid_argument("voxel grid: X_ras_ijk is singular (determinant " + std::to_string(det) + ")");
  }
  X_ijk_ras_ = X_ras_ijk_.inverse();
}

std::optional<float> sample_trilinear_at_index(const ScalarVolume& volume, const Eigen::Vector3d& ijk) {
  const auto r = trilinear<float, double>(volume, ijk, 0.0, [](float x) { return static_cast<double>(x); });
  if (!r) return std::nullopt;
  return static_cast<float>(*r);
}

std::optional<Eigen::Vector3d> sample_trilinear_at_index(const VectorVolume& volume, const Eigen::Vector3d& ijk) {
  return trilinear<std::array<float, 3>, Eigen::Vector3d>(
      volume, ijk, Eigen::Vector3d::Zero(),
      [](const std::array<float, 3>& x) { return Eigen::Vector3d(x[0], x[1], x[2]); });
}

std::optional<std::uint16_t> sample_nearest_at_index(const LabelVolume& volume, const Eigen::Vector3d& ijk) {
  std::int64_t c[3];
  for (int a = 0; a < 3; ++a) {
    std::int64_t i0;
    double f;
    if (!locate(ijk[a], volume.size[a], &i0, &f)) return std::nullopt;
    c[a] = f >= 0.5 ? i0 + 1 : i0;
  }
  return volume.at(c[0], c[1], c[2]);
}

std::optional<float> sample_trilinear(const ScalarVolume& volume, const VoxelGrid& grid, const Eigen::Vector3d& p_ras) {
  return sample_trilinear_at_index(volume, grid.index_of_ras(p_ras));
}

std::optional<Eigen::Vector3d> sample_trilinear(const VectorVolume& volume, const VoxelGrid& grid,
                                                const Eigen::Vector3d& p_ras) {
  return sample_trilinear_at_index(volume, grid.index_of_ras(p_ras));
}

std::optional<std::uint16_t> sample_nearest(const LabelVolume& volume, const VoxelGrid& grid,
                                            const Eigen::Vector3d& p_ras) {
  return sample_nearest_at_index(volume, grid.index_of_ras(p_ras));
}

VoxelGrid resampled_grid(const VoxelGrid& grid, double spacing_mm) {
  if (!(spacing_mm > 0) || !std::isfinite(spacing_mm)) {
    throw std::invalid_argument("resampled grid: spacing " + std::to_string(spacing_mm) + " mm is not positive");
  }
  std::array<std::int64_t, 3> size{};
  std::array<double, 16> X = grid.X_ras_ijk_row_major();
  for (int a = 0; a < 3; ++a) {
    const double h = grid.X_ras_ijk().col(a).head<3>().norm();
    const double extent_mm = static_cast<double>(grid.size()[a] - 1) * h;
    size[a] = static_cast<std::int64_t>(std::ceil(extent_mm / spacing_mm - 1e-9)) + 1;
    for (int r = 0; r < 3; ++r) X[4 * r + a] *= spacing_mm / h;
  }
  return VoxelGrid(size, X);
}

}  // namespace brainshift
