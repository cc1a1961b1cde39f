#include "core/registration_engine.h"
#include "core/synthetic_scene.h"
#include "test_meshes.h"

#include <catch2/catch.hpp>

#include <memory>

using namespace brainshift;

namespace {

// One coarse synthetic scene (about 1.2k nodes) and its precomputed engine, shared by
// the tests below (the precomputation takes a few seconds).
struct SceneFixture {
  Parameters parameters;
  SyntheticScene scene;
  std::unique_ptr<RegistrationEngine> engine;
  SolveResult result;
  SceneFixture() {
    // The product stops after 3 steps (its speed-accuracy knee); these tests check that
    // the iteration converges, so they give it room to.
    parameters.solver.max_steps = 20;
    SyntheticSceneOptions o;
    o.fe_spacing_mm = 10;
    o.surface_spacing_mm = 10;
    scene = make_synthetic_scene(o, parameters.material);
    engine = std::make_unique<RegistrationEngine>(scene.model);
    result = engine->solve(scene.targets, parameters);
  }
};

const SceneFixture& fixture() {
  static const SceneFixture f;
  return f;
}

double mean_vessel_error(const SceneFixture& f, const Positions& vessels) {
  double sum = 0;
  int n = 0;
  for (Eigen::Index i = 0; i < vessels.rows(); ++i) {
    if ((f.scene.model.vessels.points_mm.row(i).transpose() - f.scene.craniotomy_centre_mm).norm() > 40) continue;
    sum += (vessels.row(i) - f.scene.true_vessel_positions_mm.row(i)).norm();
    ++n;
  }
  return sum / n;
}

}  // namespace

TEST_CASE("registration converges and satisfies every constraint type", "[engine]") {
  const SceneFixture& f = fixture();
  const SolveReport& r = f.result.report;
  CAPTURE(r.message, r.steps, r.pgs_iterations);
  REQUIRE(r.converged());
  const auto& omega = r.by_kind[static_cast<int>(ConstraintKind::kDuraBilateral)];
  const auto& psi = r.by_kind[static_cast<int>(ConstraintKind::kDuraUnilateral)];
  const auto& beta = r.by_kind[static_cast<int>(ConstraintKind::kProbe)];
  const auto& phi = r.by_kind[static_cast<int>(ConstraintKind::kVessel)];
  REQUIRE(omega.rows > 0);
  REQUIRE(psi.rows > 0);
  REQUIRE(beta.rows > 0);
  REQUIRE(phi.rows > 0);
  // Linearized violations after the last step's solve: its PGS stopped at a tenth of
  // the increment before it, so the constraints hold to within the step tolerance.
  const double tol = f.parameters.solver.step_tolerance_mm;
  CHECK(r.pgs_residual_mm < tol);
  CHECK(omega.max_violation_mm < tol);
  CHECK(psi.max_violation_mm < tol);
  CHECK(beta.max_violation_mm < tol);
  CHECK(phi.max_violation_mm < tol);  // the rows not at their bound
  CHECK(psi.max_complementarity < tol * 1e-2);  // |lambda| <~ 1e-2 N times |delta| < tol
  CHECK(r.inverted_elements == 0);
  for (std::size_t j = 0; j < f.result.rows.size(); ++j) {
    const ConstraintRow& row = f.result.rows[j];
    if (row.is_unilateral()) CHECK(f.result.lambda_n[j] >= 0);
    if (row.is_bounded()) CHECK(std::abs(f.result.lambda_n[j]) <= f.parameters.constraints.max_vessel_force_n);
  }
}

TEST_CASE("registration reduces the vessel error of the synthetic shift", "[engine]") {
  const SceneFixture& f = fixture();
  const int offset = f.engine->vessel_vertex_offset();
  const Positions after = f.result.collision_positions_mm.bottomRows(f.result.collision_positions_mm.rows() - offset);
  const double before = mean_vessel_error(f, f.scene.model.vessels.points_mm);
  const double error = mean_vessel_error(f, after);
  CAPTURE(before, error);
  REQUIRE(before > 3.0);
  CHECK(error < 0.5 * before);
}

TEST_CASE("registration is deterministic", "[engine]") {
  const SceneFixture& f = fixture();
  const SolveResult again = f.engine->solve(f.scene.targets, f.parameters);
  CHECK(again.node_positions_mm == f.result.node_positions_mm);
  CHECK(again.report.steps == f.result.report.steps);
}

TEST_CASE("without data nothing moves: the rest state is the equilibrium", "[engine]") {
  const SceneFixture& f = fixture();
  const SolveResult r = f.engine->solve(IntraopTargets{}, f.parameters);
  CHECK(r.report.converged());
  CHECK((r.node_positions_mm - f.scene.model.mesh.rest_positions_mm).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("an external load reaches the corotational equilibrium", "[engine]") {
  // A box clamped at x = 0 under a gravity-like body force, no constraint: the steps
  // must end at f_el(x) + f_ext = 0 although they use K0 only.
  BrainModel model;
  model.mesh = test::box(40, 10, 10, 8, 2, 2, {1.5e-3, 0.45});
  model.fixed_nodes = test::nodes_at(model.mesh, 0, 0.0);
  model.surface.vertices_mm = model.mesh.rest_positions_mm.topRows(3);
  model.surface.triangles.resize(1, 3);
  model.surface.triangles << 0, 1, 2;
  const RegistrationEngine engine(model);
  IntraopTargets targets;
  const std::vector<Eigen::Vector3d> density(model.mesh.tet_count(), Eigen::Vector3d(0, 0, -3e-7));  // N/mm^3
  targets.external_forces_n = lumped_body_forces(model.mesh, density);
  Parameters p;
  p.solver.step_tolerance_mm = 1e-7;
  p.solver.max_steps = 1000;  // K0 steps converge linearly when rotations are large
  const SolveResult r = engine.solve(targets, p);
  CAPTURE(r.report.message, r.report.relaxation);
  REQUIRE(r.report.converged());
  const double tip = model.mesh.rest_positions_mm(0, 2) - r.node_positions_mm.col(2).minCoeff();
  CAPTURE(tip, r.report.steps);
  // Euler-Bernoulli gives w L^4 / (8 E I) = 7.7 mm; this beam, two tets thick, is
  // about 3x stiffer (locking): ~2.6 mm, some degrees of rotation at the tip.
  CHECK(tip > 1.5);
  Eigen::VectorXd f_el;
  std::vector<Eigen::Matrix3d> rotations;
  engine.fem().elastic_forces(r.node_positions_mm, f_el, rotations);
  Eigen::VectorXd residual = f_el + targets.external_forces_n;
  for (int n : model.fixed_nodes) residual.segment<3>(3 * n).setZero();
  CAPTURE(residual.norm(), targets.external_forces_n.norm());
  CHECK(residual.norm() < 1e-3 * targets.external_forces_n.norm());
}

TEST_CASE("bad models and targets are refused with a clear message", "[engine]") {
  const SceneFixture& f = fixture();
  SECTION("a Psi vertex that does not exist") {
    BrainModel m = f.scene.model;
    m.psi_vertices.push_back(1000000);
    CHECK_THROWS_WITH(RegistrationEngine(m), Catch::Contains("Psi vertex set refers to vertex 1000000"));
  }
  SECTION("a vertex in both Omega and Psi") {
    BrainModel m = f.scene.model;
    m.psi_vertices.push_back(m.omega_vertices.front());
    CHECK_THROWS_WITH(RegistrationEngine(m), Catch::Contains("both the Omega and the Psi set"));
  }
  SECTION("no fixed node") {
    BrainModel m = f.scene.model;
    m.fixed_nodes.clear();
    CHECK_THROWS_WITH(RegistrationEngine(m), Catch::Contains("no fixed node"));
  }
  SECTION("a deactivated dura vertex out of range") {
    IntraopTargets t = f.scene.targets;
    t.deactivated_dura_vertices.push_back(-3);
    CHECK_THROWS_WITH(f.engine->solve(t, f.parameters), Catch::Contains("vertex -3"));
  }
  SECTION("external forces of the wrong size") {
    IntraopTargets t;
    t.external_forces_n = Eigen::VectorXd::Zero(7);
    CHECK_THROWS_WITH(f.engine->solve(t, f.parameters), Catch::Contains("external forces have 7 entries"));
  }
  SECTION("out-of-range parameters") {
    Parameters p = f.parameters;
    p.constraints.max_vessel_force_n = -1;
    CHECK_THROWS_WITH(f.engine->solve(f.scene.targets, p), Catch::Contains("max_vessel_force_n"));
  }
}
