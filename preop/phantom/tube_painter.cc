#include "preop/phantom/tube_painter.h"

#include "preop/phantom/anatomy.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <stdexcept>
#include <string>

namespace brainshift {
namespace {

struct IndexBox {
  std::array<std::int64_t, 3> lo{}, hi{};
  bool empty = false;
};

// The voxels whose centres may lie within reach_mm of [a, b]: the segment's index-space
// bounding box grown by reach_mm / h + 1 (h the smallest voxel), clipped to the grid.
IndexBox segment_box(const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X, const std::array<double, 3>& a,
                     const std::array<double, 3>& b, double reach_mm) {
  const double h = smallest_voxel_mm(X);
  const auto ia = index_of_ras(X, a), ib = index_of_ras(X, b);
  IndexBox box;
  for (int k = 0; k < 3; ++k) {
    const double r = reach_mm / h + 1;
    box.lo[k] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(std::min(ia[k], ib[k]) - r)));
    box.hi[k] = std::min<std::int64_t>(size[k] - 1, static_cast<std::int64_t>(std::ceil(std::max(ia[k], ib[k]) + r)));
    box.empty = box.empty || box.lo[k] > box.hi[k];
  }
  return box;
}

// Squared distance (mm^2) from p to the segment [a, a + ab], ab2 = |ab|^2.
double segment_distance2(const std::array<double, 3>& p, const std::array<double, 3>& a, const std::array<double, 3>& ab,
                         double ab2) {
  const std::array<double, 3> ap{p[0] - a[0], p[1] - a[1], p[2] - a[2]};
  const double t = ab2 > 0 ? std::clamp((ap[0] * ab[0] + ap[1] * ab[1] + ap[2] * ab[2]) / ab2, 0.0, 1.0) : 0.0;
  const double dx = ap[0] - t * ab[0], dy = ap[1] - t * ab[1], dz = ap[2] - t * ab[2];
  return dx * dx + dy * dy + dz * dz;
}

}  // namespace

double smallest_voxel_mm(const std::array<double, 16>& X) {
  double h = 1e300;
  for (int c = 0; c < 3; ++c) h = std::min(h, std::sqrt(X[c] * X[c] + X[4 + c] * X[4 + c] + X[8 + c] * X[8 + c]));
  return h;
}

void paint_tube(ScalarVolume& volume, const std::array<double, 3>& a, const std::array<double, 3>& b,
                const TubeStyle& style) {
  if (!(style.blur_mm > 0)) throw std::invalid_argument("paint_tube: blur_mm " + std::to_string(style.blur_mm) + " (need > 0)");
  const double reach = style.radius_mm + 3 * style.blur_mm;
  const IndexBox box = segment_box(volume.size, volume.X_ras_ijk, a, b, reach);
  if (box.empty) return;
  const std::array<double, 3> ab{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double ab2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
  for (std::int64_t k = box.lo[2]; k <= box.hi[2]; ++k) {
    for (std::int64_t j = box.lo[1]; j <= box.hi[1]; ++j) {
      for (std::int64_t i = box.lo[0]; i <= box.hi[0]; ++i) {
        const double d = std::sqrt(segment_distance2(volume.ras_of_index(double(i), double(j), double(k)), a, ab, ab2));
        if (d > reach) continue;
        const double out = std::max(0.0, d - style.radius_mm);
        const double profile = std::exp(-out * out / (2 * style.blur_mm * style.blur_mm));
        float& v = volume.at(i, j, k);
        v = std::max(v, static_cast<float>(style.value * profile));
      }
    }
  }
}

PartialVolumeTubes::PartialVolumeTubes(const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X)
    : size_(size), X_ras_ijk_(X) {
  for (int s = 0; s < 64; ++s) {
    const double di = (s % 4 + 0.5) / 4 - 0.5, dj = ((s / 4) % 4 + 0.5) / 4 - 0.5, dk = (s / 16 + 0.5) / 4 - 0.5;
    auto& o = sample_offset_ras_mm_[static_cast<std::size_t>(s)];
    for (int r = 0; r < 3; ++r) o[r] = X[4 * r] * di + X[4 * r + 1] * dj + X[4 * r + 2] * dk;
    half_diagonal_mm_ = std::max(half_diagonal_mm_, std::sqrt(o[0] * o[0] + o[1] * o[1] + o[2] * o[2]));
  }
}

void PartialVolumeTubes::add(const std::array<double, 3>& a, const std::array<double, 3>& b, double radius_mm, float value) {
  if (!(radius_mm > 0)) throw std::invalid_argument("PartialVolumeTubes: radius " + std::to_string(radius_mm) + " mm (need > 0)");
  const IndexBox box = segment_box(size_, X_ras_ijk_, a, b, radius_mm + half_diagonal_mm_);
  if (box.empty) return;
  const std::array<double, 3> ab{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double ab2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
  const double r2 = radius_mm * radius_mm;
  const double all_in = radius_mm - half_diagonal_mm_, none_in = radius_mm + half_diagonal_mm_;
  const auto& X = X_ras_ijk_;
  for (std::int64_t k = box.lo[2]; k <= box.hi[2]; ++k) {
    for (std::int64_t j = box.lo[1]; j <= box.hi[1]; ++j) {
      for (std::int64_t i = box.lo[0]; i <= box.hi[0]; ++i) {
        const std::array<double, 3> c{X[0] * i + X[1] * j + X[2] * k + X[3], X[4] * i + X[5] * j + X[6] * k + X[7],
                                      X[8] * i + X[9] * j + X[10] * k + X[11]};
        const double d = std::sqrt(segment_distance2(c, a, ab, ab2));
        if (d >= none_in) continue;
        std::uint64_t samples = 0;
        if (d <= all_in) {
          samples = ~std::uint64_t{0};
        } else {
          for (int s = 0; s < 64; ++s) {
            const auto& o = sample_offset_ras_mm_[static_cast<std::size_t>(s)];
            if (segment_distance2({c[0] + o[0], c[1] + o[1], c[2] + o[2]}, a, ab, ab2) <= r2) samples |= std::uint64_t{1} << s;
          }
          if (samples == 0) continue;
        }
        Cover& cover = covers_[i + size_[0] * (j + size_[1] * k)];
        cover.samples |= samples;
        cover.value = std::max(cover.value, value);
      }
    }
  }
}

double PartialVolumeTubes::fraction(std::int64_t i, std::int64_t j, std::int64_t k) const {
  const auto it = covers_.find(i + size_[0] * (j + size_[1] * k));
  return it == covers_.end() ? 0.0 : std::popcount(it->second.samples) / 64.0;
}

void PartialVolumeTubes::blend_into(ScalarVolume& volume) const {
  if (volume.size != size_ || volume.X_ras_ijk != X_ras_ijk_) {
    throw std::invalid_argument("PartialVolumeTubes::blend_into: the volume is not on the tubes' grid");
  }
  for (const auto& [index, cover] : covers_) {
    const double f = std::popcount(cover.samples) / 64.0;
    float& v = volume.voxels[static_cast<std::size_t>(index)];
    v = static_cast<float>(v * (1 - f) + cover.value * f);
  }
}

}  // namespace brainshift
