// The synthetic tumor (paper §7.2: the target whose landmarks Table 1 reports): a smooth
// irregular blob, star-shaped about its centre, inserted into the anatomy's labels
// (label kTumor) and rendered into its T1 (hypointense, heterogeneous, like a low-grade
// glioma on T1).
//
// Placement: the site picks a direction from the cerebrum centre (RAS, right hemisphere;
// in the left one its x component is negated):
//   frontal (0.50, 0.75, 0.40), temporal (0.90, -0.10, -0.35), parietal (0.50, -0.55, 0.65);
// the ray from the centre along it leaves the brain at the cortex point P; the tumor
// centre sits on that ray at depth radius + cortex_gap_mm below P, moved by a seeded
// jitter of up to jitter_mm per axis. Surface: r(d) = R (1 + sum_k a_k (d . v_k)) over
// 6 seeded unit vectors v_k and amplitudes |a_k| <= irregularity / 6, so r stays within
// R (1 +- irregularity).
#pragma once

#include "preop/phantom/anatomy.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace brainshift {

enum class TumorSite { kFrontal, kTemporal, kParietal };
enum class Hemisphere { kRight, kLeft };

// "right" | "left"; throws std::invalid_argument naming the text.
Hemisphere parse_hemisphere(const std::string& text);
std::string to_string(Hemisphere hemisphere);

// "frontal" | "temporal" | "parietal"; throws std::invalid_argument naming the text.
TumorSite parse_tumor_site(const std::string& text);
std::string to_string(TumorSite site);
// Unit direction (RAS) of a site from the cerebrum centre.
std::array<double, 3> site_direction(TumorSite site);

struct TumorOptions {
  double mean_radius_mm = 11;  // R, > 0
  double irregularity = 0.2;   // in [0, 0.5)
  double cortex_gap_mm = 5;    // tissue between the tumor top and the cortex, >= 0
  double jitter_mm = 4;        // seeded placement jitter per axis, >= 0
  Hemisphere hemisphere = Hemisphere::kRight;
  float t1_value = 62;         // mean T1 inside the tumor (white matter is ~108)
};

struct Tumor {
  std::array<double, 3> centre_ras_mm{};
  std::array<double, 3> cortex_point_ras_mm{};  // P: where the site ray leaves the brain
  double mean_radius_mm = 0;
  std::vector<std::array<double, 3>> shape_directions;  // v_k
  std::vector<double> shape_amplitudes;                 // a_k
  // r(d) for a unit direction d (mm).
  double radius_mm(const std::array<double, 3>& unit_direction) const;
  bool contains(const std::array<double, 3>& p_ras) const;
};

// Inserts the tumor: labels kBrain voxels inside it become kTumor (other labels are left,
// so the tumor never eats the falx or the cerebellum) and their T1 is replaced by a
// heterogeneous hypointense value blended over 1 mm at the border. Throws
// std::invalid_argument on bad options or when the site ray never leaves the brain.
Tumor insert_tumor(Anatomy& anatomy, TumorSite site, const TumorOptions& options, std::uint64_t seed);

}  // namespace brainshift
