#include "imaging/image_grid.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace brainshift {

ImageGrid::ImageGrid(const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X_ras_ijk,
                     const std::string& what)
    : size_(size), X_ras_ijk_(X_ras_ijk) {
  std::ostringstream problem;
  for (int d = 0; d < 3; ++d)
    if (size[d] < 2) problem << "size " << size[d] << " along axis " << d << " (a 3D volume needs >= 2); ";
  const auto& X = X_ras_ijk;
  std::array<double, 3> axis[3];
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 3; ++r) axis[c][r] = X[4 * r + c];
    spacing_mm_[c] = std::sqrt(axis[c][0] * axis[c][0] + axis[c][1] * axis[c][1] + axis[c][2] * axis[c][2]);
    if (!(spacing_mm_[c] > 0) || !std::isfinite(spacing_mm_[c]))
      problem << "spacing " << spacing_mm_[c] << " mm along axis " << c << "; ";
  }
  if (problem.str().empty()) {
    for (int a = 0; a < 3; ++a)
      for (int b = a + 1; b < 3; ++b) {
        const double cosine =
            (axis[a][0] * axis[b][0] + axis[a][1] * axis[b][1] + axis[a][2] * axis[b][2]) / (spacing_mm_[a] * spacing_mm_[b]);
        if (std::abs(cosine) > 1e-4) problem << "axes " << a << " and " << b << " not orthogonal (cosine " << cosine << "); ";
      }
  }
  if (!problem.str().empty()) throw std::invalid_argument(what + ": " + problem.str());
  // Orthogonal columns: the inverse is the transpose with each row divided by spacing^2.
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) X_ijk_ras_[3 * c + r] = axis[c][r] / (spacing_mm_[c] * spacing_mm_[c]);
  int n = 0;
  for (int dk = -1; dk <= 1; ++dk)
    for (int dj = -1; dj <= 1; ++dj)
      for (int di = -1; di <= 1; ++di) {
        if (di == 0 && dj == 0 && dk == 0) continue;
        const double len = std::sqrt(di * di * spacing_mm_[0] * spacing_mm_[0] + dj * dj * spacing_mm_[1] * spacing_mm_[1] +
                                     dk * dk * spacing_mm_[2] * spacing_mm_[2]);
        neighbours_[n++] = {di, dj, dk, len};
      }
}

void ImageGrid::check_voxel_count(std::size_t count, const std::string& what) const {
  if (count != static_cast<std::size_t>(voxel_count())) {
    std::ostringstream s;
    s << what << ": holds " << count << " voxels, its size says " << voxel_count();
    throw std::invalid_argument(s.str());
  }
}

double ImageGrid::min_spacing_mm() const { return std::min({spacing_mm_[0], spacing_mm_[1], spacing_mm_[2]}); }

std::array<std::int64_t, 3> ImageGrid::ijk(std::int64_t linear) const {
  return {linear % size_[0], linear / size_[0] % size_[1], linear / (size_[0] * size_[1])};
}

std::array<double, 3> ImageGrid::ras(std::int64_t linear) const {
  const auto [i, j, k] = ijk(linear);
  const auto& X = X_ras_ijk_;
  return {X[0] * i + X[1] * j + X[2] * k + X[3], X[4] * i + X[5] * j + X[6] * k + X[7],
          X[8] * i + X[9] * j + X[10] * k + X[11]};
}

std::array<double, 3> ImageGrid::continuous_index(const std::array<double, 3>& p_ras) const {
  const double d[3] = {p_ras[0] - X_ras_ijk_[3], p_ras[1] - X_ras_ijk_[7], p_ras[2] - X_ras_ijk_[11]};
  std::array<double, 3> index{};
  for (int r = 0; r < 3; ++r) index[r] = X_ijk_ras_[3 * r] * d[0] + X_ijk_ras_[3 * r + 1] * d[1] + X_ijk_ras_[3 * r + 2] * d[2];
  return index;
}

double distance_mm(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  const double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

}  // namespace brainshift
