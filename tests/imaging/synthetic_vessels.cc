#include "tests/imaging/synthetic_vessels.h"

#include "imaging/image_grid.h"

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

namespace {
double min_spacing_mm(const std::array<double, 16>& X) {
  double best = std::numeric_limits<double>::infinity();
  for (int c = 0; c < 3; ++c) best = std::min(best, std::sqrt(X[c] * X[c] + X[4 + c] * X[4 + c] + X[8 + c] * X[8 + c]));
  return best;
}
double distance(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}
std::array<double, 3> normalise(const std::array<double, 3>& a) {
  const double n = std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  return {a[0] / n, a[1] / n, a[2] / n};
}
}  // namespace

ScalarVolume render_mra(const TubeTree& tree, const TubeTree& other, const MraScene& scene,
                        const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X, unsigned seed) {
  ScalarVolume v = make_volume<float>(size, X);
  const double voxel = min_spacing_mm(X);
  std::mt19937 random(seed);
  std::normal_distribution<float> noise(0.f, 10.f);
  auto fraction = [&](double signed_mm) { return std::clamp(0.5 - signed_mm / voxel, 0.0, 1.0); };
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const auto p = v.ras_of_index(i, j, k);
        double value = 5 + 95 * fraction(distance(p, scene.head_centre_ras_mm) - scene.head_radius_mm);
        double vessel = fraction(tube_signed_distance_mm(tree, p));
        if (!other.segments.empty()) vessel = std::max(vessel, fraction(tube_signed_distance_mm(other, p)));
        value += (320 - value) * vessel;
        value += (400 - value) * fraction(distance(p, scene.blob_centre_ras_mm) - scene.blob_radius_mm);
        v.at(i, j, k) = std::max(0.f, static_cast<float>(value) + noise(random));
      }
  return v;
}

ScalarVolume render_doppler(const TubeTree& tree, const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X,
                            const std::array<double, 3>& probe_ras, unsigned seed, float noise_fraction) {
  ScalarVolume v = make_volume<float>(size, X);
  const double voxel = min_spacing_mm(X);
  std::mt19937 random(seed);
  std::uniform_real_distribution<float> uniform(0.f, 1.f);
  std::normal_distribution<float> flow_noise(0.f, 15.f);
  const double tan_half_angle = std::tan(40 * M_PI / 180);
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const auto p = v.ras_of_index(i, j, k);
        const double depth = probe_ras[2] - p[2];
        const double off_axis = std::hypot(p[0] - probe_ras[0], p[1] - probe_ras[1]);
        if (depth <= 0 || depth > 50 || off_axis > depth * tan_half_angle) continue;
        const double fraction = std::clamp(0.5 - tube_signed_distance_mm(tree, p) / voxel, 0.0, 1.0);
        float value = 0;
        if (fraction > 0) value = std::max(0.f, static_cast<float>(220 * fraction) + flow_noise(random));
        else if (uniform(random) < noise_fraction) value = 1 + 39 * uniform(random);
        v.at(i, j, k) = value;
      }
  return v;
}

std::array<double, 3> ProbeFrame::local(const std::array<double, 3>& p) const {
  const double d[3] = {p[0] - origin_ras[0], p[1] - origin_ras[1], p[2] - origin_ras[2]};
  auto dot = [&](const std::array<double, 3>& a) { return a[0] * d[0] + a[1] * d[1] + a[2] * d[2]; };
  return {dot(u), dot(v), dot(w)};
}

ProbeFrame tilted_probe(const std::array<double, 3>& origin_ras) {
  const auto w = normalise({0.25, -0.15, -1});
  const double uw = w[0];  // u starts as (1, 0, 0), Gram-Schmidt against w
  const auto u = normalise({1 - uw * w[0], -uw * w[1], -uw * w[2]});
  const std::array<double, 3> v{w[1] * u[2] - w[2] * u[1], w[2] * u[0] - w[0] * u[2], w[0] * u[1] - w[1] * u[0]};
  return {origin_ras, u, v, w};
}

ScalarVolume render_bmode(const ProbeFrame& probe, double half_u_mm, double half_v_mm, double depth_mm,
                          const std::array<std::int64_t, 3>& size, const std::array<double, 16>& X, unsigned seed) {
  ScalarVolume v = make_volume<float>(size, X);
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> uniform(1e-12, 1.0);
  auto rayleigh = [&](double scale) { return scale * std::sqrt(-2 * std::log(uniform(random))); };
  for (std::int64_t k = 0; k < size[2]; ++k)
    for (std::int64_t j = 0; j < size[1]; ++j)
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const auto q = probe.local(v.ras_of_index(i, j, k));
        if (std::abs(q[0]) > half_u_mm || std::abs(q[1]) > half_v_mm || q[2] < 0 || q[2] > depth_mm) continue;
        double value = 1 + rayleigh(40 * std::exp(-q[2] / 30));
        if (q[2] < 1.5) value = 200 + rayleigh(20);
        if (q[2] > depth_mm - 1.5 && std::abs(q[0]) <= 4 && std::abs(q[1]) <= 4) value = 300;
        v.at(i, j, k) = static_cast<float>(value);
      }
  return v;
}

double nearest_mm(const std::vector<std::array<double, 3>>& points, const std::array<double, 3>& q) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& p : points) best = std::min(best, distance_mm(p, q));
  return best;
}

}  // namespace brainshift::testing
