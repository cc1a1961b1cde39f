#include "tests/imaging/synthetic_vessels.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace brainshift::testing {
namespace {

std::array<double, 3> add(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return {a[0] + b[0], a[1] + b[1], a[2] + b[2]};
}

// Distance from p to segment s and the segment parameter t in [0, 1] of the closest point.
double segment_distance(const TubeSegment& s, const std::array<double, 3>& p, double& t) {
  double ab[3], ap[3], len2 = 0, dot = 0;
  for (int d = 0; d < 3; ++d) {
    ab[d] = s.b_ras_mm[d] - s.a_ras_mm[d];
    ap[d] = p[d] - s.a_ras_mm[d];
    len2 += ab[d] * ab[d];
    dot += ab[d] * ap[d];
  }
  t = len2 > 0 ? std::clamp(dot / len2, 0.0, 1.0) : 0.0;
  double d2 = 0;
  for (int d = 0; d < 3; ++d) d2 += (ap[d] - t * ab[d]) * (ap[d] - t * ab[d]);
  return std::sqrt(d2);
}

}  // namespace

TubeTree reference_tree(const std::array<double, 3>& c, double scale) {
  auto at = [&](double x, double y, double z) { return add(c, {scale * x, scale * y, scale * z}); };
  const auto n0 = at(-16, -2, -12), n1 = at(0, 0, 0), n2 = at(15, 5, 9), n3 = at(9, -14, -5), n4 = at(7, 2, 4),
             n5 = at(3, 14, 10);
  TubeTree tree;
  tree.segments = {{n0, n1, 2.0, 1.8}, {n1, n4, 1.6, 1.5}, {n4, n2, 1.3, 1.2}, {n4, n5, 1.3, 1.2}, {n1, n3, 1.5, 1.3}};
  tree.junctions_ras_mm = {n1, n4};
  tree.ends_ras_mm = {n0, n2, n3, n5};
  return tree;
}

std::array<double, 16> grid_matrix(const std::array<std::int64_t, 3>& size, const std::array<double, 3>& spacing_mm,
                                   const std::array<double, 3>& centre_ras_mm, const std::array<double, 3>& axis,
                                   double angle_deg) {
  const double n = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  const double x = axis[0] / n, y = axis[1] / n, z = axis[2] / n;
  const double a = angle_deg * M_PI / 180, c = std::cos(a), s = std::sin(a), t = 1 - c;
  const double R[3][3] = {{t * x * x + c, t * x * y - s * z, t * x * z + s * y},
                          {t * x * y + s * z, t * y * y + c, t * y * z - s * x},
                          {t * x * z - s * y, t * y * z + s * x, t * z * z + c}};
  std::array<double, 16> X{};
  for (int r = 0; r < 3; ++r) {
    double offset = 0;
    for (int col = 0; col < 3; ++col) {
      X[4 * r + col] = R[r][col] * spacing_mm[col];
      offset += X[4 * r + col] * 0.5 * static_cast<double>(size[col] - 1);
    }
    X[4 * r + 3] = centre_ras_mm[r] - offset;
  }
  X[15] = 1;
  return X;
}

double centreline_distance_mm(const TubeTree& tree, const std::array<double, 3>& p) {
  double best = std::numeric_limits<double>::infinity(), t = 0;
  for (const auto& s : tree.segments) best = std::min(best, segment_distance(s, p, t));
  return best;
}

double tube_signed_distance_mm(const TubeTree& tree, const std::array<double, 3>& p) {
  double best = std::numeric_limits<double>::infinity(), t = 0;
  for (const auto& s : tree.segments) {
    const double d = segment_distance(s, p, t);
    best = std::min(best, d - ((1 - t) * s.radius_a_mm + t * s.radius_b_mm));
  }
  return best;
}

Volume<std::uint8_t> render_mask(const TubeTree& tree, const std::array<std::int64_t, 3>& size,
                                 const std::array<double, 16>& X_ras_ijk) {
  auto mask = make_volume<std::uint8_t>(size, X_ras_ijk);
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i)
        mask.at(i, j, k) = tube_signed_distance_mm(tree, mask.ras_of_index(i, j, k)) <= 0 ? 1 : 0;
  return mask;
}

ScalarVolume render_intensity(const TubeTree& tree, const std::array<std::int64_t, 3>& size,
                              const std::array<double, 16>& X_ras_ijk, float background, float vessel, float noise_sd,
                              unsigned seed) {
  auto volume = make_volume<float>(size, X_ras_ijk);
  double min_spacing = std::numeric_limits<double>::infinity();
  for (int c = 0; c < 3; ++c)
    min_spacing = std::min(min_spacing, std::sqrt(X_ras_ijk[c] * X_ras_ijk[c] + X_ras_ijk[4 + c] * X_ras_ijk[4 + c] +
                                                  X_ras_ijk[8 + c] * X_ras_ijk[8 + c]));
  std::mt19937 random(seed);
  std::normal_distribution<float> noise(0.f, noise_sd);
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const double d = tube_signed_distance_mm(tree, volume.ras_of_index(i, j, k));
        const float fraction = static_cast<float>(std::clamp(0.5 - d / min_spacing, 0.0, 1.0));
        const float value = background + (vessel - background) * fraction + (noise_sd > 0 ? noise(random) : 0.f);
        volume.at(i, j, k) = std::max(value, 0.f);
      }
  return volume;
}

}  // namespace brainshift::testing
