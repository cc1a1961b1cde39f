#include "preop/phantom/ellipsoid_anatomy.h"

#include "preop/phantom/label_numbers.h"
#include "preop/phantom/seeding.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace brainshift {
namespace {

struct Ellipsoid {
  std::array<double, 3> centre, radii;
  // Normalized radius: < 1 inside.
  double rho(const std::array<double, 3>& p) const {
    double s = 0;
    for (int a = 0; a < 3; ++a) s += std::pow((p[a] - centre[a]) / radii[a], 2);
    return std::sqrt(s);
  }
  // Approximate depth (mm) below the surface of an inside point.
  double depth_mm(const std::array<double, 3>& p) const {
    const double r_min = std::min({radii[0], radii[1], radii[2]});
    return (1 - rho(p)) * r_min;
  }
};

}  // namespace

Anatomy make_ellipsoid_anatomy(const EllipsoidAnatomyOptions& options, std::uint64_t seed) {
  if (!(options.voxel_mm > 0) || !(options.scale > 0)) {
    throw std::invalid_argument("ellipsoid anatomy: voxel size " + std::to_string(options.voxel_mm) + " mm and scale " +
                                std::to_string(options.scale) + " must be positive");
  }
  namespace L = phantom_labels;
  const double s = options.scale, h = options.voxel_mm;
  const Ellipsoid cerebrum{{0, 0, 10 * s}, {66 * s, 82 * s, 54 * s}};
  const Ellipsoid cerebellum{{0, -48 * s, -30 * s}, {46 * s, 26 * s, 18 * s}};
  const double gap_mm = 3 * s;
  const Ellipsoid cerebellum_grown{cerebellum.centre,
                                   {cerebellum.radii[0] + gap_mm, cerebellum.radii[1] + gap_mm, cerebellum.radii[2] + gap_mm}};
  const Ellipsoid ventricle_r{{12 * s, 0, 14 * s}, {5 * s, 24 * s, 7 * s}};
  const Ellipsoid ventricle_l{{-12 * s, 0, 14 * s}, {5 * s, 24 * s, 7 * s}};

  // Grid: a voxel centre exactly on x = 0; bounds cover the brain and the brainstem.
  const double x_max = 72 * s, y_max = 90 * s, z_min = -66 * s, z_max = 68 * s;
  const std::int64_t half_x = static_cast<std::int64_t>(std::ceil(x_max / h));
  const std::array<std::int64_t, 3> size{2 * half_x + 1, static_cast<std::int64_t>(std::ceil(2 * y_max / h)) + 1,
                                         static_cast<std::int64_t>(std::ceil((z_max - z_min) / h)) + 1};
  const std::array<double, 16> X{h, 0, 0, -h * half_x, 0, h, 0, -y_max, 0, 0, h, z_min, 0, 0, 0, 1};

  std::mt19937_64 rng(derive_seed(seed, "ellipsoid-anatomy"));
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<std::array<double, 3>> sulcus_normals;
  for (int n = 0; n < options.sulcus_count; ++n) {
    std::array<double, 3> v{gauss(rng), gauss(rng), gauss(rng)};
    const double norm = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (double& c : v) c /= norm;
    sulcus_normals.push_back(v);
  }

  Anatomy anatomy;
  anatomy.name = "ellipsoid";
  anatomy.labels = make_volume<std::uint16_t>(size, X, L::kBackground);
  anatomy.t1 = make_volume<float>(size, X, 0.0f);
  anatomy.midline_x_mm = 0;
  anatomy.csf_t1_threshold = 50;
  double centroid[3] = {0, 0, 0};
  std::int64_t cerebrum_count = 0;
  for (std::int64_t k = 0; k < size[2]; ++k) {
    for (std::int64_t j = 0; j < size[1]; ++j) {
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const auto p = anatomy.labels.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        std::uint16_t label = L::kBackground;
        float t1 = 0;
        const bool in_brainstem = std::hypot(p[0], p[1] + 18 * s) <= 11 * s && p[2] >= -62 * s && p[2] <= -30 * s;
        if (cerebellum.rho(p) <= 1) {
          label = L::kCerebellum;
          t1 = 85;
        } else if (in_brainstem) {
          label = L::kBrainstem;
          t1 = 100;
        } else if (cerebrum.rho(p) <= 1 && cerebellum_grown.rho(p) <= 1) {
          if (p[2] > cerebellum.centre[2]) {
            label = L::kTentorium;
            t1 = 35;
          }
        } else if (cerebrum.rho(p) <= 1) {
          label = L::kBrain;
          const double depth = cerebrum.depth_mm(p);
          t1 = depth < 3 * s ? 75 : 108;
          if (ventricle_r.rho(p) <= 1 || ventricle_l.rho(p) <= 1) t1 = 35;
          if (depth < 10 * s) {
            for (const auto& n : sulcus_normals) {
              const double d = n[0] * (p[0] - cerebrum.centre[0]) + n[1] * (p[1] - cerebrum.centre[1]) +
                               n[2] * (p[2] - cerebrum.centre[2]);
              if (std::abs(d) < 0.5 * h) t1 = 35;
            }
          }
          const bool on_midline = i == half_x;
          const bool in_callosum = std::pow(p[1] / (40 * s), 2) + std::pow((p[2] - 12 * s) / (22 * s), 2) < 1;
          if (on_midline && p[2] > -10 * s && !in_callosum) {
            label = L::kFalx;
            t1 = 35;
          } else {
            centroid[0] += p[0], centroid[1] += p[1], centroid[2] += p[2];
            ++cerebrum_count;
          }
        }
        if (t1 > 0) t1 = static_cast<float>(std::max(1.0, t1 + 3.0 * gauss(rng)));
        anatomy.labels.at(i, j, k) = label;
        anatomy.t1.at(i, j, k) = t1;
      }
    }
  }
  for (int a = 0; a < 3; ++a) anatomy.centre_ras_mm[a] = centroid[a] / static_cast<double>(cerebrum_count);
  return anatomy;
}

}  // namespace brainshift
