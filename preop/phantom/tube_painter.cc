#include "preop/phantom/tube_painter.h"

#include "preop/phantom/anatomy.h"

#include <algorithm>
#include <cmath>

namespace brainshift {

double smallest_voxel_mm(const std::array<double, 16>& X) {
  double h = 1e300;
  for (int c = 0; c < 3; ++c) h = std::min(h, std::sqrt(X[c] * X[c] + X[4 + c] * X[4 + c] + X[8 + c] * X[8 + c]));
  return h;
}

void paint_tube(ScalarVolume& volume, const std::array<double, 3>& a, const std::array<double, 3>& b,
                const TubeStyle& style) {
  const double h = smallest_voxel_mm(volume.X_ras_ijk);
  const double reach = style.blur_mm > 0 ? style.radius_mm + 3 * style.blur_mm : style.radius_mm + h;
  const auto ia = index_of_ras(volume.X_ras_ijk, a), ib = index_of_ras(volume.X_ras_ijk, b);
  std::array<std::int64_t, 3> lo, hi;
  for (int k = 0; k < 3; ++k) {
    const double r = reach / h + 1;  // index units (h is the smallest voxel)
    lo[k] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor(std::min(ia[k], ib[k]) - r)));
    hi[k] = std::min<std::int64_t>(volume.size[k] - 1, static_cast<std::int64_t>(std::ceil(std::max(ia[k], ib[k]) + r)));
    if (lo[k] > hi[k]) return;
  }
  const std::array<double, 3> ab{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
  const double ab2 = ab[0] * ab[0] + ab[1] * ab[1] + ab[2] * ab[2];
  for (std::int64_t k = lo[2]; k <= hi[2]; ++k) {
    for (std::int64_t j = lo[1]; j <= hi[1]; ++j) {
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i) {
        const auto p = volume.ras_of_index(double(i), double(j), double(k));
        const std::array<double, 3> ap{p[0] - a[0], p[1] - a[1], p[2] - a[2]};
        const double t = ab2 > 0 ? std::clamp((ap[0] * ab[0] + ap[1] * ab[1] + ap[2] * ab[2]) / ab2, 0.0, 1.0) : 0.0;
        const double dx = ap[0] - t * ab[0], dy = ap[1] - t * ab[1], dz = ap[2] - t * ab[2];
        const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (d > reach) continue;
        double profile;
        if (style.blur_mm > 0) {
          const double out = std::max(0.0, d - style.radius_mm);
          profile = std::exp(-out * out / (2 * style.blur_mm * style.blur_mm));
        } else {
          profile = std::clamp((style.radius_mm + 0.5 * h - d) / h, 0.0, 1.0);
        }
        float& v = volume.at(i, j, k);
        v = std::max(v, static_cast<float>(style.value * profile));
      }
    }
  }
}

}  // namespace brainshift
