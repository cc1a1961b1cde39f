// The registration driver (intraop/intraop_registration.h) on the engine's procedural
// scene (core/synthetic_scene.h): a known sag at a craniotomy, US vessel points and a
// footprint made from it.
#include "intraop/intraop_registration.h"

#include "core/synthetic_scene.h"

#include <catch2/catch.hpp>

#include <Eigen/Geometry>

using namespace brainshift;

namespace {

struct Fixture {
  SyntheticScene scene;
  RegistrationEngine engine;
  UsData data;
  Fixture()
      : scene(make_synthetic_scene(options(), MaterialParameters{})), engine(scene.model) {
    data.vessel_points_mm = scene.targets.us_vessel_points_mm;
    data.footprint_mm = scene.targets.footprint_mm;
    data.footprint_dense_mm = scene.targets.footprint_mm;
  }
  static SyntheticSceneOptions options() {
    SyntheticSceneOptions o;
    o.fe_spacing_mm = 8;
    o.surface_spacing_mm = 8;
    o.footprint_sampling_mm = 5;
    return o;
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

double mean_vessel_error_mm(const Fixture& f, const Positions& collision_positions) {
  const int surface = static_cast<int>(f.scene.model.surface.vertices_mm.rows());
  const Positions moved = collision_positions.bottomRows(collision_positions.rows() - surface);
  return (moved - f.scene.true_vessel_positions_mm).rowwise().norm().mean();
}

}  // namespace

TEST_CASE("the biomechanical registration reduces the vessel error and opens the dura at the craniotomy", "[intraop]") {
  const Fixture& f = fixture();
  const IntraopResult r = register_intraop(f.engine, f.data, Parameters{}, RegistrationMethod::kBiomechanical);
  const double before = (f.scene.model.vessels.points_mm - f.scene.true_vessel_positions_mm).rowwise().norm().mean();
  const double after = mean_vessel_error_mm(f, r.collision_positions_mm);
  INFO("vessel error before " << before << " mm, after " << after << " mm");
  CHECK(after < 0.5 * before);
  CAPTURE(r.solve.message);
  CHECK(r.solve.converged());
  CHECK(r.solve.inverted_elements == 0);
  CHECK(r.warnings.empty());
  REQUIRE_FALSE(r.craniotomy.deactivated_dura_vertices.empty());
  for (int v : r.craniotomy.deactivated_dura_vertices) {
    const Eigen::Vector3d p = f.scene.model.surface.vertices_mm.row(v);
    CHECK((p - f.scene.craniotomy_centre_mm).norm() < 60);
  }
  CHECK(r.node_positions_mm.rows() == f.scene.model.mesh.node_count());
  std::vector<std::string> names;
  for (const auto& s : r.stages) names.push_back(s.name);
  CHECK(names == std::vector<std::string>{"craniotomy", "solve"});
}

TEST_CASE("continuing from a previous result moves it by at most the contacts' linearization error", "[intraop]") {
  // The result is an equilibrium of the rows detected at its start (solver.max_redetections
  // = 0); detected anew at the result they differ, by the fresh residual and violation
  // the report gives (measured on this scene: 0.54 and 0.43 mm). Continuing from the
  // result solves on those rows: it converges, moves the nodes by no more than that
  // (measured 0.52 mm) and leaves a smaller linearization error (0.21 mm).
  const Fixture& f = fixture();
  const Parameters p;
  const IntraopResult first = register_intraop(f.engine, f.data, p, RegistrationMethod::kBiomechanical);
  const IntraopResult again =
      register_intraop(f.engine, f.data, p, RegistrationMethod::kBiomechanical, first.node_positions_mm);
  CAPTURE(first.solve.fresh_residual_mm, first.solve.fresh_violation_mm, again.solve.fresh_residual_mm);
  REQUIRE(first.solve.converged());
  CHECK(again.solve.converged());
  CHECK(again.solve.steps <= first.solve.steps);
  const double moved_mm = (again.node_positions_mm - first.node_positions_mm).rowwise().norm().maxCoeff();
  CAPTURE(moved_mm);
  CHECK(moved_mm <= first.solve.fresh_residual_mm + first.solve.fresh_violation_mm + p.solver.step_tolerance_mm);
  CHECK(again.solve.fresh_residual_mm < first.solve.fresh_residual_mm);
}

TEST_CASE("the rigid baseline recovers a pure rigid motion of the vessels", "[intraop]") {
  const Fixture& f = fixture();
  RigidTransform motion;
  motion.rotation = Eigen::AngleAxisd(0.05, Eigen::Vector3d(0.3, 0.2, 1.0).normalized()).toRotationMatrix();
  motion.translation_mm = Eigen::Vector3d(2.0, -3.0, 4.0);
  UsData d = f.data;
  d.vessel_points_mm = motion.apply(f.scene.model.vessels.points_mm);
  const IntraopResult r = register_intraop(f.engine, d, Parameters{}, RegistrationMethod::kRigid);
  CHECK((r.rigid.rotation - motion.rotation).norm() < 1e-3);
  CHECK((r.rigid.translation_mm - motion.translation_mm).norm() < 0.05);
  CHECK((r.node_positions_mm - motion.apply(f.scene.model.mesh.rest_positions_mm)).rowwise().norm().maxCoeff() < 0.2);
}

TEST_CASE("sparse vessels are flagged, a footprint outside the model is refused", "[intraop]") {
  const Fixture& f = fixture();
  UsData sparse = f.data;
  sparse.vessel_points_mm = f.data.vessel_points_mm.topRows(3);
  const IntraopResult r = register_intraop(f.engine, sparse, Parameters{}, RegistrationMethod::kBiomechanical);
  CHECK(r.too_sparse);
  REQUIRE_FALSE(r.warnings.empty());
  CHECK_THAT(r.warnings.front(), Catch::Contains("too sparse"));

  UsData away = f.data;
  away.footprint_mm.rowwise() += Eigen::RowVector3d(0, 0, 60);
  away.footprint_dense_mm = away.footprint_mm;
  CHECK_THROWS_WITH(register_intraop(f.engine, away, Parameters{}, RegistrationMethod::kBiomechanical),
                    Catch::Contains("outside the model"));
  UsData no_vessel = f.data;
  no_vessel.vessel_points_mm.resize(0, 3);
  CHECK_THROWS_WITH(register_intraop(f.engine, no_vessel, Parameters{}, RegistrationMethod::kRigid),
                    Catch::Contains("at least 3 US vessel points"));
  CHECK_THROWS_WITH(registration_method_from_string("elastic"), Catch::Contains("unknown registration method"));
}

TEST_CASE("a rigid pre-alignment absorbs a localization error", "[intraop]") {
  const Fixture& f = fixture();
  UsData shifted = f.data;
  const Eigen::RowVector3d offset(0, 6, 3);  // tracking error of the whole acquisition
  shifted.vessel_points_mm.rowwise() += offset;
  shifted.footprint_mm.rowwise() += offset;
  shifted.footprint_dense_mm.rowwise() += offset;
  Parameters p;
  p.intraop.rigid_prealign = kPrealignAlways;
  const IntraopResult r = register_intraop(f.engine, shifted, p, RegistrationMethod::kBiomechanical);
  // In the intraop frame the result sits on the shifted data: compare with the truth moved the same way.
  Positions truth = f.scene.true_vessel_positions_mm;
  truth.rowwise() += offset;
  const int surface = static_cast<int>(f.scene.model.surface.vertices_mm.rows());
  const Positions moved = r.collision_positions_mm.bottomRows(r.collision_positions_mm.rows() - surface);
  const double before = (f.scene.model.vessels.points_mm - truth).rowwise().norm().mean();
  const double after = (moved - truth).rowwise().norm().mean();
  INFO("before " << before << " mm, after " << after << " mm, pre-alignment " << r.prealignment.translation_mm.transpose());
  CHECK(after < 0.5 * before);
  CHECK(r.prealignment.translation_mm.norm() > 3);
}

TEST_CASE("a localization error that lifts the probe out of the brain is reported and pre-aligned, one that lowers "
          "it is not",
          "[intraop]") {
  // The scene's craniotomy faces +z and its footprint lies about 4-6 mm inside the preop
  // surface (the sag). Data moved 12 mm up put it well outside; moved 3 mm down it only
  // looks like more brain shift, which nothing in the data can tell apart.
  const Fixture& f = fixture();
  const auto moved = [&](double dz_mm) {
    UsData d = f.data;
    const Eigen::RowVector3d offset(0, 0, dz_mm);
    d.vessel_points_mm.rowwise() += offset;
    d.footprint_mm.rowwise() += offset;
    d.footprint_dense_mm.rowwise() += offset;
    return d;
  };
  const Parameters defaults;
  REQUIRE(defaults.intraop.rigid_prealign == kPrealignWhenSuspected);
  const IntraopResult lifted = register_intraop(f.engine, moved(12), defaults, RegistrationMethod::kBiomechanical);
  CAPTURE(lifted.footprint_elevation_mm, lifted.prealignment.translation_mm.transpose());
  CHECK(lifted.footprint_elevation_mm > defaults.intraop.footprint_outside_limit_mm);
  CHECK(lifted.localization_suspected);
  CHECK(lifted.prealigned);
  REQUIRE_FALSE(lifted.warnings.empty());
  CHECK_THAT(lifted.warnings.front(), Catch::Contains("outside the preop brain surface") &&
                                          Catch::Contains("intraop.footprint_outside_limit_mm") &&
                                          Catch::Contains("pre-aligned"));
  // Pre-aligned, the result follows the data rigidly (a patient registration error): it
  // lies near the truth moved by the same offset.
  Positions truth = f.scene.true_vessel_positions_mm;
  truth.rowwise() += Eigen::RowVector3d(0, 0, 12);
  const int surface = static_cast<int>(f.scene.model.surface.vertices_mm.rows());
  const Positions vessels = lifted.collision_positions_mm.bottomRows(lifted.collision_positions_mm.rows() - surface);
  const double before = (f.scene.model.vessels.points_mm - truth).rowwise().norm().mean();
  const double after = (vessels - truth).rowwise().norm().mean();
  CAPTURE(before, after);
  CHECK(after < 0.5 * before);
  CHECK(lifted.solve.converged());

  Parameters follow = defaults;
  follow.intraop.rigid_prealign = kPrealignNever;
  const IntraopResult followed = register_intraop(f.engine, moved(12), follow, RegistrationMethod::kBiomechanical);
  CHECK(followed.localization_suspected);
  CHECK_FALSE(followed.prealigned);
  REQUIRE_FALSE(followed.warnings.empty());
  CHECK_THAT(followed.warnings.front(), Catch::Contains("the result follows them"));

  const IntraopResult lowered = register_intraop(f.engine, moved(-3), defaults, RegistrationMethod::kBiomechanical);
  CAPTURE(lowered.footprint_elevation_mm);
  CHECK_FALSE(lowered.localization_suspected);
  CHECK_FALSE(lowered.prealigned);
  CHECK(lowered.warnings.empty());

  // The limit decides: raised above the lifted footprint's elevation, neither warning nor
  // pre-alignment.
  Parameters tolerant = defaults;
  tolerant.intraop.footprint_outside_limit_mm = lifted.footprint_elevation_mm + 0.5;
  const IntraopResult tolerated = register_intraop(f.engine, moved(12), tolerant, RegistrationMethod::kBiomechanical);
  CHECK_FALSE(tolerated.localization_suspected);
  CHECK_FALSE(tolerated.prealigned);
}
