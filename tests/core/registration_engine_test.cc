#include "core/registration_engine.h"
#include "core/contact_force_bound.h"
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
    SyntheticSceneOptions o;
    o.fe_spacing_mm = 10;
    o.surface_spacing_mm = 10;
    scene = make_synthetic_scene(o, parameters.material);
    // The probe rows read the footprint at the sampling it was decimated to.
    parameters.constraints.footprint_decimation_mm = o.footprint_sampling_mm;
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
  CAPTURE(r.message, r.steps, r.active_set_iterations, r.pgs_fallbacks);
  REQUIRE(r.converged());
  const auto& omega = r.by_kind[static_cast<int>(ConstraintKind::kDuraBilateral)];
  const auto& psi = r.by_kind[static_cast<int>(ConstraintKind::kDuraUnilateral)];
  const auto& beta = r.by_kind[static_cast<int>(ConstraintKind::kProbe)];
  const auto& phi = r.by_kind[static_cast<int>(ConstraintKind::kVessel)];
  REQUIRE(omega.rows > 0);
  REQUIRE(psi.rows > 0);
  REQUIRE(beta.rows > 0);
  REQUIRE(phi.rows > 0);
  // Linearized violations after the last step's solve: it stopped at a tenth of
  // the increment before it, so the constraints hold to within the step tolerance.
  const double tol = f.parameters.solver.step_tolerance_mm;
  CHECK(r.constraint_residual_mm < tol);
  CHECK(omega.max_violation_mm < tol);
  CHECK(psi.max_violation_mm < tol);
  CHECK(beta.max_violation_mm < tol);
  CHECK(phi.max_violation_mm < tol);  // the rows not at their bound
  CHECK(psi.max_complementarity < tol * 1e-2);  // |lambda| <~ 1e-2 N times |delta| < tol
  CHECK(r.inverted_elements == 0);
  for (std::size_t j = 0; j < f.result.rows.size(); ++j) {
    const ConstraintRow& row = f.result.rows[j];
    if (row.is_unilateral()) CHECK(f.result.lambda_n[j] >= 0);
    if (row.is_bounded()) CHECK(std::abs(f.result.lambda_n[j]) <= row.upper_force_n * (1 + 1e-12));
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

TEST_CASE("a vessel force bound of 0 is derived by the inclusion rule from the vessel step and d_t", "[engine]") {
  const SceneFixture& f = fixture();
  Parameters p = f.parameters;
  p.constraints.max_vessel_force_n = 0;
  const SolveResult r = f.engine->solve(f.scene.targets, p);
  const double expected = inclusion_force_bound_n(p.material.youngs_modulus_brain_n_per_mm2, p.material.poisson_ratio,
                                                  p.constraints.vessel_decimation_mm, p.constraints.outlier_threshold_mm);
  int vessel_rows = 0;
  for (std::size_t j = 0; j < r.rows.size(); ++j) {
    if (r.rows[j].kind != ConstraintKind::kVessel) continue;
    ++vessel_rows;
    CHECK(r.rows[j].upper_force_n == Approx(expected));
    CHECK(std::abs(r.lambda_n[j]) <= expected * (1 + 1e-12));
  }
  CHECK(vessel_rows > 0);
  // 24 pi mu a d_t (1 - nu) / (5 - 6 nu) with a = 2.5 mm / sqrt(pi): 1.97e-2 N for the defaults.
  CHECK(expected == Approx(1.973e-2).epsilon(1e-3));
}

TEST_CASE("US vessel points biased into the sweep by a cut edge do not pull the vessels in", "[engine]") {
  // Every US point moved 1.5 mm along +x, as the centreline of a vessel cut lengthwise by
  // an edge facing +x lies inside its true axis. Bounded rows follow the bias; with the
  // edge normal given, the rows across it are one-sided and leave the vessels near the
  // unbiased result (the rows whose segment runs within 30 degrees of x stay bounded).
  const SceneFixture& f = fixture();
  const Eigen::Vector3d into_sweep = Eigen::Vector3d::UnitX();
  IntraopTargets biased = f.scene.targets;
  biased.us_vessel_points_mm.rowwise() += 1.5 * into_sweep.transpose();
  const SolveResult bounded = f.engine->solve(biased, f.parameters);
  biased.us_vessel_edge_normals = Positions(biased.us_vessel_points_mm.rows(), 3);
  biased.us_vessel_edge_normals.rowwise() = into_sweep.transpose();
  const SolveResult one_sided = f.engine->solve(biased, f.parameters);
  REQUIRE(bounded.report.converged());
  REQUIRE(one_sided.report.converged());
  CHECK(one_sided.report.vessel_filter.edge_one_sided > 0);
  CHECK(one_sided.report.inverted_elements == 0);
  const int offset = f.engine->vessel_vertex_offset();
  auto mean_shift_x = [&](const SolveResult& r) {  // against the unbiased result, vessels near the craniotomy
    double sum = 0;
    int n = 0;
    for (Eigen::Index i = offset; i < r.collision_positions_mm.rows(); ++i) {
      if ((f.scene.model.vessels.points_mm.row(i - offset).transpose() - f.scene.craniotomy_centre_mm).norm() > 40)
        continue;
      sum += r.collision_positions_mm(i, 0) - f.result.collision_positions_mm(i, 0);
      ++n;
    }
    return sum / n;
  };
  const double followed = mean_shift_x(bounded), held = mean_shift_x(one_sided);
  CAPTURE(followed, held);
  CHECK(followed > 0.5);
  CHECK(std::abs(held) < 0.5 * followed);
  // The one-sided rows keep their law: lambda in [0, f_max], satisfied unless at the bound.
  int one_sided_rows = 0;
  for (std::size_t j = 0; j < one_sided.rows.size(); ++j) {
    const ConstraintRow& row = one_sided.rows[j];
    if (row.kind != ConstraintKind::kVessel || !row.is_unilateral()) continue;
    ++one_sided_rows;
    CHECK(one_sided.lambda_n[j] >= 0);
    CHECK(one_sided.lambda_n[j] <= row.upper_force_n * (1 + 1e-12));
  }
  CHECK(one_sided_rows == one_sided.report.vessel_filter.edge_one_sided);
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

namespace {

// A load on the single free node farthest from the fixed base, along -z, of `newtons`.
IntraopTargets point_load(const SceneFixture& f, double newtons) {
  const auto& x0 = f.scene.model.mesh.rest_positions_mm;
  Eigen::Index top = 0;
  x0.col(2).maxCoeff(&top);
  IntraopTargets t;
  t.external_forces_n = Eigen::VectorXd::Zero(3 * x0.rows());
  t.external_forces_n[3 * top + 2] = -newtons;
  return t;
}

// The size (mm) of the first step a unit point load asks for: steps scale linearly with
// the load at the rest state (K0 is the rest tangent).
double first_step_per_newton_mm(const SceneFixture& f) {
  Parameters p = f.parameters;
  p.solver.max_steps = 1;
  p.solver.step_tolerance_mm = 1e-12;  // the rest state must not count as converged
  const SolveResult r = f.engine->solve(point_load(f, 1e-6), p);
  REQUIRE(r.report.steps == 1);
  return r.report.largest_increment_mm / 1e-6;
}

}  // namespace

TEST_CASE("every solve status is reached, and the report describes the state returned", "[engine]") {
  const SceneFixture& f = fixture();
  const double per_newton = first_step_per_newton_mm(f);
  REQUIRE(per_newton > 0);
  const Positions& rest = f.scene.model.mesh.rest_positions_mm;

  SECTION("max_steps: one step taken, then the report of the state it reached") {
    Parameters p = f.parameters;
    p.solver.max_steps = 1;
    const SolveResult r = f.engine->solve(f.scene.targets, p);
    CHECK(r.report.status == SolveStatus::kMaxSteps);
    CHECK(r.report.steps == 1);
    CHECK_FALSE(r.report.converged());
    // The residual is that of the returned state: above the tolerance, as the status says.
    CHECK(r.report.residual_mm + r.report.violation_mm >= p.solver.step_tolerance_mm);
    REQUIRE(r.lambda_n.size() == static_cast<Eigen::Index>(r.rows.size()));
    // The rows were detected at the returned positions: a dura row's violation is
    // recomputed from them.
    int checked = 0;
    for (const ConstraintRow& row : r.rows) {
      if (row.kind != ConstraintKind::kDuraUnilateral) continue;
      const Eigen::Vector3d xj = r.collision_positions_mm.row(row.vertices[0]).transpose();
      const Eigen::Vector3d rest_j = f.scene.model.surface.vertices_mm.row(row.vertices[0]).transpose();
      CHECK(row.normal.dot(xj - rest_j) == Approx(row.violation_mm).margin(0.05));  // dura ~ the rest surface
      if (++checked == 20) break;
    }
    CHECK(checked > 0);
  }
  SECTION("stopped: a point load whose steps invert elements at every length tried") {
    // A first step of 400 mm: the lengths over half the model (about 60 mm) are refused,
    // the shorter ones crush the tets around the loaded node, at this step or a later one.
    // Without the compression barrier: with it the tets resist and the steps creep on.
    Parameters p = f.parameters;
    p.solver.barrier_volume_ratio = 0;
    const SolveResult r = f.engine->solve(point_load(f, 400 / per_newton), p);
    CAPTURE(r.report.message, r.report.steps);
    CHECK(r.report.status == SolveStatus::kStopped);
    CHECK_THAT(r.report.message, Catch::Contains("inverts"));
    CHECK(r.report.line_search_backtracks >= 5);
    CHECK(r.report.inverted_elements == 0);  // no inverting step was taken
    CHECK(r.report.residual_mm > f.parameters.solver.step_tolerance_mm);
  }
  SECTION("diverged: a point load asking for a step longer than half the model at every length") {
    const SolveResult r = f.engine->solve(point_load(f, 1e4 / per_newton), f.parameters);
    CAPTURE(r.report.message);
    CHECK(r.report.status == SolveStatus::kDiverged);
    CHECK_THAT(r.report.message, Catch::Contains("half the model"));
    CHECK(r.node_positions_mm == rest);
  }
  SECTION("converged: a moderate point load reaches equilibrium in a few steps, no element inverted") {
    const SolveResult r = f.engine->solve(point_load(f, 3 / per_newton), f.parameters);
    CAPTURE(r.report.message, r.report.steps);
    CHECK(r.report.status == SolveStatus::kConverged);
    CHECK(r.report.residual_mm < f.parameters.solver.step_tolerance_mm);
    CHECK(r.report.inverted_elements == 0);
    // The element figures are those of the returned state.
    const TetMesh& mesh = f.scene.model.mesh;
    double min_ratio = 1;
    int below = 0;
    for (int t = 0; t < mesh.tet_count(); ++t) {
      const double j = mesh.signed_volume(t, r.node_positions_mm) / mesh.signed_volume(t, rest);
      min_ratio = std::min(min_ratio, j);
      below += j < f.parameters.solver.barrier_volume_ratio;
    }
    CHECK(r.report.min_volume_ratio == Approx(min_ratio));
    CHECK(r.report.barrier_elements == below);
  }
}

TEST_CASE("a single footprint point pressed 5 mm into the brain reaches equilibrium without inversion", "[engine]") {
  const SceneFixture& f = fixture();
  const auto& surface = f.scene.model.surface.vertices_mm;
  Eigen::Index top = 0;
  surface.col(2).maxCoeff(&top);
  IntraopTargets t;
  t.footprint_mm = surface.row(top) - Eigen::RowVector3d(0, 0, 5);
  for (const double depth_bound_mm : {2.0, 10.0}) {
    CAPTURE(depth_bound_mm);
    Parameters p = f.parameters;
    p.constraints.probe_max_indentation_mm = depth_bound_mm;
    p.constraints.footprint_decimation_mm = 5;  // a rim of 3.75 mm around the lone point reaches a node of the 10 mm mesh
    const SolveResult r = f.engine->solve(t, p);
    CAPTURE(r.report.message, r.report.steps);
    CHECK(r.report.converged());
    CHECK(r.report.inverted_elements == 0);
    const auto& beta = r.report.by_kind[static_cast<int>(ConstraintKind::kProbe)];
    REQUIRE(beta.rows == 1);
    // The surface point under the probe went down: by the 5 mm asked when the bound lets
    // the row push that far (violation under the tolerance), less when the row sits at
    // its bound.
    const double moved_mm = surface(top, 2) - r.collision_positions_mm(top, 2);
    CAPTURE(moved_mm);
    CHECK(moved_mm > 1.0);
    if (beta.at_force_bound == 0) CHECK(beta.max_violation_mm < p.solver.step_tolerance_mm);
    CHECK(r.lambda_n.maxCoeff() <= r.rows[0].upper_force_n * (1 + 1e-9));
  }
}
