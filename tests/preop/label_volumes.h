// A small synthetic segmentation for the preop tests: an ellipsoidal brain (radii
// 60 x 70 x 50 mm, centred at the RAS origin) split by a falx at x = 0 (above the
// tentorium), a tentorium shelf over a posterior cerebellum, a brainstem column on
// the midline and a spherical tumor (radius 12 mm) in the right (x > 0) hemisphere.
// Label numbers are the config defaults (core/parameters.h). Voxels of `spacing_mm`,
// axis-aligned RAS geometry unless `oblique` rotates and flips the index axes.
#pragma once

#include "core/parameters.h"
#include "core/volume.h"

#include <cmath>
#include <cstdint>

namespace brainshift::test {

struct LabelScene {
  double tumor_x_mm = 30, tumor_y_mm = 20, tumor_z_mm = 15, tumor_radius_mm = 12;
};

inline LabelVolume synthetic_labels(double spacing_mm = 2.0, const LabelScene& scene = {}, bool oblique = false) {
  const LabelParameters n;
  const std::int64_t size = static_cast<std::int64_t>(std::ceil(150.0 / spacing_mm));
  // Index (i, j, k) -> RAS: centred grid; `oblique` flips i (LPS-like handedness) and
  // rotates by 10 degrees about S.
  const double c = oblique ? std::cos(0.1745) : 1.0, s = oblique ? std::sin(0.1745) : 0.0;
  const double flip = oblique ? -1.0 : 1.0;
  const double h = spacing_mm, o = -0.5 * h * static_cast<double>(size - 1);
  std::array<double, 16> X{flip * c * h, -s * h, 0, 0, flip * s * h, c * h, 0, 0, 0, 0, h, o, 0, 0, 0, 1};
  // Translation so that the centre voxel sits at the origin.
  X[3] = -(X[0] + X[1]) * 0.5 * static_cast<double>(size - 1);
  X[7] = -(X[4] + X[5]) * 0.5 * static_cast<double>(size - 1);
  LabelVolume v = make_volume<std::uint16_t>({size, size, size}, X, 0);
  for (std::int64_t k = 0; k < size; ++k) {
    for (std::int64_t j = 0; j < size; ++j) {
      for (std::int64_t i = 0; i < size; ++i) {
        const auto p = v.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        const double x = p[0], y = p[1], z = p[2];
        if ((x * x) / 3600 + (y * y) / 4900 + (z * z) / 2500 > 1) continue;
        std::uint16_t label = static_cast<std::uint16_t>(n.brain);
        const bool posterior_low = y < -20 && z < -15;
        if (posterior_low) label = static_cast<std::uint16_t>(n.cerebellum);
        if (y < -20 && z >= -15 && z < -15 + 1.5 * spacing_mm) label = static_cast<std::uint16_t>(n.tentorium);
        if (std::abs(x) < 0.75 * spacing_mm && z > -10) label = static_cast<std::uint16_t>(n.falx);
        if (std::hypot(x, y + 5) < 10 && z < -12) label = static_cast<std::uint16_t>(n.brainstem);
        const double dx = x - scene.tumor_x_mm, dy = y - scene.tumor_y_mm, dz = z - scene.tumor_z_mm;
        if (dx * dx + dy * dy + dz * dz < scene.tumor_radius_mm * scene.tumor_radius_mm)
          label = static_cast<std::uint16_t>(n.tumor);
        v.at(i, j, k) = label;
      }
    }
  }
  return v;
}

}  // namespace brainshift::test
