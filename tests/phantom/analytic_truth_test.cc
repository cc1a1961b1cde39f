// The analytic ground-truth family (issue 13) and the FE family's amplitude option.
#include "preop/phantom/analytic_truth.h"
#include "preop/phantom/label_numbers.h"
#include "test_case.h"

#include <catch2/catch.hpp>

#include <cmath>

namespace brainshift {
namespace {

Eigen::Vector3d vec(const std::array<double, 3>& p) { return {p[0], p[1], p[2]}; }

GroundTruth analytic(double amplitude_mm, double attenuation_mm = 25) {
  const auto& c = test::simulated_case(1);
  AnalyticTruthOptions o;
  o.amplitude_mm = amplitude_mm;
  o.attenuation_mm = attenuation_mm;
  GroundTruthOptions mesh = test::test_ground_truth_options();
  return analytic_brain_shift(c.anatomy, c.tumor, mesh, o, 1);
}

}  // namespace

TEST_CASE("analytic truth: ||grad u|| <= 0.5 and det(I + grad u) > 0 on every tet, up to 10 mm", "[analytic_truth]") {
  for (const double amplitude : {4.0, 7.0, 10.0}) {
    CAPTURE(amplitude);
    const GroundTruth t = analytic(amplitude);
    const DeformationCheck check = check_deformation(t.mesh().mesh(), t.deformed_positions_mm());
    CHECK(check.max_gradient_norm <= 0.5);
    CHECK(check.min_jacobian > 0);
    CHECK(t.report().max_displacement_gradient == Approx(check.max_gradient_norm));
    CHECK(t.report().inverted_elements == 0);
    CHECK(t.report().max_displacement_mm > 0.5 * amplitude);
    CHECK(t.report().max_displacement_mm < 1.2 * amplitude);
  }
}

TEST_CASE("analytic truth: a sag towards the craniotomy that decays with depth, zero across the midline",
          "[analytic_truth]") {
  const auto& c = test::simulated_case(1);
  const GroundTruth t = analytic(7);
  const Eigen::Vector3d centre = vec(t.craniotomy().centre_ras_mm), n = vec(t.craniotomy().outward_normal);
  const Eigen::Vector3d shallow = centre - 5 * n, deep = centre - 50 * n;
  REQUIRE(label_at(c.anatomy.labels, {deep.x(), deep.y(), deep.z()}) != phantom_labels::kBackground);
  const Eigen::Vector3d u_shallow = t.forward(shallow) - shallow, u_deep = t.forward(deep) - deep;
  CAPTURE(u_shallow.transpose(), u_deep.transpose());
  CHECK(u_shallow.dot(-n) > 0.8 * u_shallow.norm());  // mostly along gravity, -n
  CHECK(u_shallow.norm() > 2.0);
  CHECK(u_deep.norm() < 0.5 * u_shallow.norm());
  // The other hemisphere does not move; on the midline plane (the falx) nothing moves.
  const Eigen::Vector3d mirrored(2 * c.anatomy.midline_x_mm - shallow.x(), shallow.y(), shallow.z());
  CHECK((t.forward(mirrored) - mirrored).norm() == 0);
  const Positions& x0 = t.mesh().mesh().rest_positions_mm;
  int midline_nodes = 0;
  for (int v = 0; v < x0.rows(); ++v) {
    if (std::abs(x0(v, 0) - c.anatomy.midline_x_mm) > 1e-9) continue;
    ++midline_nodes;
    CHECK((t.deformed_positions_mm().row(v) - x0.row(v)).norm() < 1e-9);
  }
  CHECK(midline_nodes > 0);
}

TEST_CASE("analytic truth: the same seed gives the same shift", "[analytic_truth]") {
  CHECK(analytic(7).deformed_positions_mm() == analytic(7).deformed_positions_mm());
}

TEST_CASE("analytic truth: a deformation over the gradient bound is refused", "[analytic_truth]") {
  // A 15 mm sag attenuated over 3 mm folds the tissue near the falx.
  CHECK_THROWS_WITH(analytic(15, 3), Catch::Contains("max ||grad u||"));
  CHECK_THROWS_WITH(analytic(20), Catch::Contains("amplitude"));
}

TEST_CASE("FE truth with an amplitude: the same field scaled to that largest displacement", "[ground_truth]") {
  const auto& c = test::simulated_case(1);
  GroundTruthOptions o = test::test_ground_truth_options();
  o.amplitude_mm = 8;
  const GroundTruth scaled = simulate_brain_shift(c.anatomy, c.tumor, o, 1);
  CHECK(scaled.report().max_displacement_mm == Approx(8).epsilon(1e-9));
  const double ratio = 8 / c.truth->report().max_displacement_mm;
  const Positions& x0 = c.truth->mesh().mesh().rest_positions_mm;
  const Positions u_natural = c.truth->deformed_positions_mm() - x0, u_scaled = scaled.deformed_positions_mm() - x0;
  CHECK((u_scaled - ratio * u_natural).cwiseAbs().maxCoeff() < 1e-9);
  CHECK(scaled.report().max_displacement_gradient == Approx(ratio * c.truth->report().max_displacement_gradient));
}
}  // namespace brainshift
