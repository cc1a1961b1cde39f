#include "core/contact_force_bound.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace brainshift {

namespace {

// The patch radius a = h / sqrt(pi), after checking the inputs (the bound's name leads the
// message, the depth's names the last).
double patch_radius_mm(const char* bound, double e, double nu, double spacing_mm, const char* depth, double depth_mm) {
  const auto refuse = [&](const std::string& what, double value) {
    throw std::invalid_argument(std::string(bound) + ": " + what + " = " + std::to_string(value) + " is out of range");
  };
  if (!(e > 0) || !std::isfinite(e)) refuse("Young's modulus (N/mm^2)", e);
  if (!(nu > -1 && nu < 0.5)) refuse("Poisson ratio", nu);
  if (!(spacing_mm > 0) || !std::isfinite(spacing_mm)) refuse("row spacing (mm)", spacing_mm);
  if (!(depth_mm > 0) || !std::isfinite(depth_mm)) refuse(std::string(depth) + " (mm)", depth_mm);
  return spacing_mm / std::sqrt(M_PI);
}

}  // namespace

double contact_force_bound_n(double e, double nu, double spacing_mm, double max_indentation_mm) {
  const double a = patch_radius_mm("contact force bound", e, nu, spacing_mm, "indentation", max_indentation_mm);
  return 2 * a * e / (1 - nu * nu) * max_indentation_mm;
}

double inclusion_force_bound_n(double e, double nu, double spacing_mm, double max_displacement_mm) {
  const double a = patch_radius_mm("inclusion force bound", e, nu, spacing_mm, "displacement", max_displacement_mm);
  const double mu = e / (2 * (1 + nu));
  return 24 * M_PI * mu * a * max_displacement_mm * (1 - nu) / (5 - 6 * nu);
}

}  // namespace brainshift
