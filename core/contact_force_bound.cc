#include "core/contact_force_bound.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace brainshift {

double contact_force_bound_n(double e, double nu, double spacing_mm, double max_indentation_mm) {
  const auto refuse = [](const std::string& what, double value) {
    throw std::invalid_argument("contact force bound: " + what + " = " + std::to_string(value) + " is out of range");
  };
  if (!(e > 0) || !std::isfinite(e)) refuse("Young's modulus (N/mm^2)", e);
  if (!(nu > -1 && nu < 0.5)) refuse("Poisson ratio", nu);
  if (!(spacing_mm > 0) || !std::isfinite(spacing_mm)) refuse("row spacing (mm)", spacing_mm);
  if (!(max_indentation_mm > 0) || !std::isfinite(max_indentation_mm)) refuse("indentation (mm)", max_indentation_mm);
  const double radius_mm = spacing_mm / std::sqrt(M_PI);
  return 2 * radius_mm * e / (1 - nu * nu) * max_indentation_mm;
}

}  // namespace brainshift
