#include "core/contact_force_bound.h"

#include <catch2/catch.hpp>

#include <cmath>

using namespace brainshift;

TEST_CASE("contact force bound: the flat-punch force 2 a E d / (1 - nu^2) with a = h / sqrt(pi)", "[bound]") {
  // E = 1.5e-3 N/mm^2, nu = 0.45, h = 5 mm, d = 2 mm:
  // a = 5 / 1.7725 = 2.8209 mm; E* = 1.5e-3 / 0.7975 = 1.8809e-3; F = 2 a E* d = 2.1223e-2 N.
  CHECK(contact_force_bound_n(1.5e-3, 0.45, 5, 2) == Approx(2.1223e-2).epsilon(1e-4));
  // Linear in E, in the spacing and in the depth.
  const double f = contact_force_bound_n(1.5e-3, 0.45, 5, 2);
  CHECK(contact_force_bound_n(3e-3, 0.45, 5, 2) == Approx(2 * f));
  CHECK(contact_force_bound_n(1.5e-3, 0.45, 10, 2) == Approx(2 * f));
  CHECK(contact_force_bound_n(1.5e-3, 0.45, 5, 6) == Approx(3 * f));
}

TEST_CASE("inclusion force bound: a rigid sphere of radius a = h / sqrt(pi) dragged inside an elastic solid", "[bound]") {
  // E = 1.5e-3 N/mm^2, nu = 0.45, h = 2.5 mm, d = 1.5 mm: a = 1.4105 mm, mu = 5.1724e-4 N/mm^2,
  // F = 24 pi mu a d (1 - nu) / (5 - 6 nu) = 1.9731e-2 N.
  const double f = inclusion_force_bound_n(1.5e-3, 0.45, 2.5, 1.5);
  CHECK(f == Approx(1.9731e-2).epsilon(1e-4));
  // Stiffer than the surface punch of the same patch: tissue on every side.
  CHECK(f / contact_force_bound_n(1.5e-3, 0.45, 2.5, 1.5) == Approx(2.479).epsilon(1e-3));
  // Near incompressibility it tends to Stokes' drag 6 pi mu a d, mu = E / 3.
  const double a = 2.5 / std::sqrt(M_PI);
  CHECK(inclusion_force_bound_n(1.5e-3, 0.4999999, 2.5, 1.5) == Approx(6 * M_PI * (1.5e-3 / 3) * a * 1.5).epsilon(1e-5));
  // Linear in E, the spacing and the displacement.
  CHECK(inclusion_force_bound_n(3e-3, 0.45, 2.5, 1.5) == Approx(2 * f));
  CHECK(inclusion_force_bound_n(1.5e-3, 0.45, 5, 1.5) == Approx(2 * f));
  CHECK(inclusion_force_bound_n(1.5e-3, 0.45, 2.5, 4.5) == Approx(3 * f));
  CHECK_THROWS_WITH(inclusion_force_bound_n(1.5e-3, 0.5, 2.5, 1.5), Catch::Contains("inclusion force bound: Poisson"));
  CHECK_THROWS_WITH(inclusion_force_bound_n(1.5e-3, 0.45, 2.5, 0), Catch::Contains("displacement (mm) = 0"));
}

TEST_CASE("contact force bound refuses values out of range, naming them", "[bound]") {
  CHECK_THROWS_WITH(contact_force_bound_n(0, 0.45, 5, 2), Catch::Contains("Young's modulus"));
  CHECK_THROWS_WITH(contact_force_bound_n(1e-3, 0.5, 5, 2), Catch::Contains("Poisson"));
  CHECK_THROWS_WITH(contact_force_bound_n(1e-3, 0.45, -1, 2), Catch::Contains("spacing"));
  CHECK_THROWS_WITH(contact_force_bound_n(1e-3, 0.45, 5, NAN), Catch::Contains("indentation"));
}
