#include "preop/phantom/anatomy.h"

#include "preop/phantom/label_numbers.h"

#include <cmath>
#include <stdexcept>

namespace brainshift {

std::array<double, 3> index_of_ras(const std::array<double, 16>& X, const std::array<double, 3>& p) {
  // Inverse of the upper 3x3 block by the adjugate.
  const double a = X[0], b = X[1], c = X[2], d = X[4], e = X[5], f = X[6], g = X[8], h = X[9], i = X[10];
  const double det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
  if (std::abs(det) < 1e-12) throw std::invalid_argument("X_ras_ijk is singular");
  const double q0 = p[0] - X[3], q1 = p[1] - X[7], q2 = p[2] - X[11];
  return {((e * i - f * h) * q0 - (b * i - c * h) * q1 + (b * f - c * e) * q2) / det,
          (-(d * i - f * g) * q0 + (a * i - c * g) * q1 - (a * f - c * d) * q2) / det,
          ((d * h - e * g) * q0 - (a * h - b * g) * q1 + (a * e - b * d) * q2) / det};
}

std::uint16_t label_at(const LabelVolume& labels, const std::array<double, 3>& p_ras) {
  const auto ijk = index_of_ras(labels.X_ras_ijk, p_ras);
  std::array<std::int64_t, 3> n;
  for (int a = 0; a < 3; ++a) {
    n[a] = static_cast<std::int64_t>(std::lround(ijk[a]));
    if (n[a] < 0 || n[a] >= labels.size[a]) return phantom_labels::kBackground;
  }
  return labels.at(n[0], n[1], n[2]);
}

float t1_at(const ScalarVolume& t1, const std::array<double, 3>& p_ras) {
  const auto ijk = index_of_ras(t1.X_ras_ijk, p_ras);
  std::array<std::int64_t, 3> lo;
  std::array<double, 3> w;
  for (int a = 0; a < 3; ++a) {
    if (!(ijk[a] >= 0) || ijk[a] > static_cast<double>(t1.size[a] - 1)) return 0.0f;
    lo[a] = std::min<std::int64_t>(static_cast<std::int64_t>(std::floor(ijk[a])), t1.size[a] - 2);
    lo[a] = std::max<std::int64_t>(lo[a], 0);
    w[a] = ijk[a] - static_cast<double>(lo[a]);
  }
  double v = 0;
  for (int c = 0; c < 8; ++c) {
    const int di = c & 1, dj = (c >> 1) & 1, dk = (c >> 2) & 1;
    const double weight = (di ? w[0] : 1 - w[0]) * (dj ? w[1] : 1 - w[1]) * (dk ? w[2] : 1 - w[2]);
    if (weight == 0) continue;
    v += weight * t1.at(std::min(lo[0] + di, t1.size[0] - 1), std::min(lo[1] + dj, t1.size[1] - 1),
                        std::min(lo[2] + dk, t1.size[2] - 1));
  }
  return static_cast<float>(v);
}

}  // namespace brainshift
