#include "core/registration_engine.h"

#include "core/projected_gauss_seidel.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <set>
#include <tuple>
#include <stdexcept>

namespace brainshift {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

void check_vertex_set(const std::vector<int>& vertices, Eigen::Index count, const std::string& name) {
  for (int v : vertices) {
    if (v < 0 || v >= count) {
      throw std::invalid_argument(name + " refers to vertex " + std::to_string(v) + " outside [0, " +
                                  std::to_string(count) + ")");
    }
  }
}

constexpr double kMinRelaxation = 0.125;
// A step this many times larger than the one before ends the solve.
constexpr double kMaxStepGrowth = 2.0;
// Footprint points within this radius give the local plane of the probe face (mm).
constexpr double kBeamFitRadiusMm = 15.0;

// Identifies a row across steps: its kind, its source (dura vertex, footprint point,
// US point) and its rank among the rows of that source (Phi has two).
using RowKey = std::tuple<int, int, int>;

std::map<RowKey, double> keyed_forces(const std::vector<ConstraintRow>& rows, const Eigen::VectorXd& lambda) {
  std::map<RowKey, double> out;
  std::map<std::pair<int, int>, int> rank;
  for (std::size_t j = 0; j < rows.size(); ++j) {
    const int kind = static_cast<int>(rows[j].kind);
    out[{kind, rows[j].source, rank[{kind, rows[j].source}]++}] = lambda[j];
  }
  return out;
}

// The previous step's forces as the starting point of this step's solve.
Eigen::VectorXd warm_start(const std::map<RowKey, double>& previous, const std::vector<ConstraintRow>& rows) {
  Eigen::VectorXd lambda = Eigen::VectorXd::Zero(rows.size());
  std::map<std::pair<int, int>, int> rank;
  for (std::size_t j = 0; j < rows.size(); ++j) {
    const int kind = static_cast<int>(rows[j].kind);
    const auto it = previous.find({kind, rows[j].source, rank[{kind, rows[j].source}]++});
    if (it != previous.end()) lambda[j] = it->second;
  }
  return lambda;
}

BrainModel validated(BrainModel model) {
  model.validate();
  return model;
}

Positions stacked_collision_vertices(const BrainModel& m) {
  Positions p(m.surface.vertices_mm.rows() + m.vessels.points_mm.rows(), 3);
  p << m.surface.vertices_mm, m.vessels.points_mm;
  return p;
}

}  // namespace

void BrainModel::validate() const {
  mesh.validate();
  if (fixed_nodes.empty()) throw std::invalid_argument("the model has no fixed node (the brainstem base)");
  check_vertex_set(fixed_nodes, mesh.node_count(), "fixed node set");
  surface.validate();
  if (surface.triangles.rows() == 0) throw std::invalid_argument("the brain surface mesh has no triangle");
  vessels.validate();
  check_vertex_set(omega_vertices, surface.vertices_mm.rows(), "Omega vertex set");
  check_vertex_set(psi_vertices, surface.vertices_mm.rows(), "Psi vertex set");
  const std::set<int> omega(omega_vertices.begin(), omega_vertices.end());
  for (int v : psi_vertices) {
    if (omega.count(v)) {
      throw std::invalid_argument("surface vertex " + std::to_string(v) + " is in both the Omega and the Psi set");
    }
  }
}

void apply_material_parameters(TetMesh& mesh, const MaterialParameters& m) {
  mesh.assign_materials({m.youngs_modulus_brain_n_per_mm2, m.poisson_ratio},
                        {m.youngs_modulus_tumor_n_per_mm2, m.poisson_ratio});
}

std::string to_string(SolveStatus status) {
  switch (status) {
    case SolveStatus::kConverged: return "converged";
    case SolveStatus::kMaxSteps: return "max_steps";
    case SolveStatus::kStoppedGrowing: return "stopped_growing";
    case SolveStatus::kDiverged: return "diverged";
  }
  return "unknown";
}

RegistrationEngine::RegistrationEngine(BrainModel model) : RegistrationEngine(std::move(model), nullptr) {}

RegistrationEngine::RegistrationEngine(BrainModel model, Compliance precomputed)
    : RegistrationEngine(std::move(model), &precomputed) {}

RegistrationEngine::RegistrationEngine(BrainModel model, Compliance* precomputed)
    : model_(validated(std::move(model))), fem_(model_.mesh) {
  auto t = Clock::now();
  const Eigen::SparseMatrix<double> k0 = fem_.rest_stiffness();
  timings_.assembly_s = seconds_since(t);

  t = Clock::now();
  k0_ = std::make_unique<SparseCholesky>(k0, model_.fixed_nodes);
  timings_.factorization_s = seconds_since(t);

  t = Clock::now();
  mapping_ = BarycentricMapping(model_.mesh, stacked_collision_vertices(model_));
  jacobian_ = mapping_.jacobian(model_.mesh.node_count());
  timings_.mapping_s = seconds_since(t);

  t = Clock::now();
  if (precomputed == nullptr) {
    compliance_ = Compliance(*k0_, jacobian_);
  } else {
    if (precomputed->vertex_count() != mapping_.point_count()) {
      throw std::invalid_argument("stored compliance covers " + std::to_string(precomputed->vertex_count()) +
                                  " collision vertices, the model has " + std::to_string(mapping_.point_count()));
    }
    compliance_ = std::move(*precomputed);
  }
  timings_.compliance_s = seconds_since(t);

  t = Clock::now();
  dura_ = std::make_unique<PnTriangleSurface>(model_.surface);
  timings_.dura_surface_s = seconds_since(t);
}

SolveResult RegistrationEngine::solve(const IntraopTargets& targets, const Parameters& parameters) const {
  parameters.validate();
  const auto start = Clock::now();
  const int n = model_.mesh.node_count();
  const int surface_count = static_cast<int>(model_.surface.vertices_mm.rows());
  if (targets.external_forces_n.size() != 0 && targets.external_forces_n.size() != 3 * n) {
    throw std::invalid_argument("external forces have " + std::to_string(targets.external_forces_n.size()) +
                                " entries, expected 3 x " + std::to_string(n) + " nodes");
  }
  check_vertex_set(targets.deactivated_dura_vertices, surface_count, "deactivated dura vertex set");
  if (targets.initial_positions_mm.rows() != 0 &&
      (targets.initial_positions_mm.rows() != n || !targets.initial_positions_mm.allFinite())) {
    throw std::invalid_argument("initial positions have " + std::to_string(targets.initial_positions_mm.rows()) +
                                " rows (or non-finite values), expected " + std::to_string(n) + " finite nodes");
  }
  if (!targets.footprint_mm.allFinite() || !targets.us_vessel_points_mm.allFinite()) {
    throw std::invalid_argument("intraop targets contain non-finite coordinates");
  }

  // Active dura vertices: the craniotomy opens the dura (§5.2.4).
  const std::set<int> open(targets.deactivated_dura_vertices.begin(), targets.deactivated_dura_vertices.end());
  std::vector<int> omega, psi;
  for (int v : model_.omega_vertices) if (!open.count(v)) omega.push_back(v);
  for (int v : model_.psi_vertices) if (!open.count(v)) psi.push_back(v);

  // The probe beam at each footprint point, fixed for the solve (constraint_detection.h).
  const Eigen::Vector3d interior = model_.mesh.rest_positions_mm.colwise().mean().transpose();
  const Positions beams = probe_beam_directions(targets.footprint_mm, interior, kBeamFitRadiusMm);

  const Eigen::VectorXd f_ext =
      targets.external_forces_n.size() ? targets.external_forces_n : Eigen::VectorXd::Zero(3 * n);
  const auto& cp = parameters.constraints;
  PgsOptions pgs_options;
  pgs_options.max_iterations = parameters.solver.pgs_max_iterations;

  SolveResult result;
  SolveReport& report = result.report;
  Positions x = targets.initial_positions_mm.rows() ? targets.initial_positions_mm : model_.mesh.rest_positions_mm;
  std::vector<Eigen::Matrix3d> rotations;
  Eigen::VectorXd f_el;
  PgsResult pgs;
  std::map<RowKey, double> previous_forces;
  double relaxation = 1.0, previous_increment = 0;
  // No step of a brain-shift registration moves a node by half the model's size.
  const double max_increment_mm =
      0.5 * (model_.mesh.rest_positions_mm.colwise().maxCoeff() - model_.mesh.rest_positions_mm.colwise().minCoeff()).norm();

  for (int step = 1; step <= parameters.solver.max_steps; ++step) {
    report.steps = step;
    auto t = Clock::now();
    const ElementStateReport state = fem_.elastic_forces(x, f_el, rotations);
    report.timings.forces_s += seconds_since(t);
    if (!state.finite) {
      report.status = SolveStatus::kDiverged;
      report.message = "elastic forces became non-finite at step " + std::to_string(step);
      break;
    }

    t = Clock::now();
    const Eigen::VectorXd x_free = k0_->solve(Eigen::VectorXd(f_el + f_ext));
    const Eigen::VectorXd collision_free = jacobian_ * x_free;
    report.timings.free_motion_s += seconds_since(t);

    t = Clock::now();
    const Positions collision_x = mapping_.apply(x);
    const Positions surface_x = collision_x.topRows(surface_count);
    const Positions vessels_x = collision_x.bottomRows(collision_x.rows() - surface_count);
    std::vector<ConstraintRow> rows;
    detect_dura_contacts(*dura_, surface_x, omega, ConstraintKind::kDuraBilateral, rows);
    detect_dura_contacts(*dura_, surface_x, psi, ConstraintKind::kDuraUnilateral, rows);
    detect_probe_contacts(model_.surface.triangles, surface_x, targets.footprint_mm, beams, rows);
    report.vessel_filter = detect_vessel_contacts(model_.vessels, vessels_x, surface_count,
                                                  targets.us_vessel_points_mm, cp.outlier_threshold_mm,
                                                  cp.max_vessel_force_n, rows);
    Eigen::VectorXd delta_free(rows.size());
    for (std::size_t j = 0; j < rows.size(); ++j) delta_free[j] = rows[j].violation_mm + rows[j].dot(collision_free);
    report.timings.detection_s += seconds_since(t);

    t = Clock::now();
    DelassusOperator w(compliance_, rows);
    report.timings.compliance_s += seconds_since(t);
    t = Clock::now();
    // Inexact steps: each step's constraint problem is solved to a tenth of the last
    // increment (never looser than needed, never tighter than solver.pgs_tolerance_mm),
    // since a step that will move the nodes by millimetres needs no micrometre forces.
    pgs_options.tolerance_mm = std::max(parameters.solver.pgs_tolerance_mm, 0.1 * report.last_increment_mm);
    pgs = solve_projected_gauss_seidel(w, rows, delta_free, pgs_options, warm_start(previous_forces, rows));
    report.pgs_residual_mm = pgs.residual_mm;
    report.timings.pgs_s += seconds_since(t);
    report.pgs_iterations += pgs.iterations;
    report.pgs_unconverged_steps += !pgs.converged;
    report.pgs_columns_built += w.columns_built();

    t = Clock::now();
    Eigen::VectorXd collision_forces = Eigen::VectorXd::Zero(3 * collision_x.rows());
    for (std::size_t j = 0; j < rows.size(); ++j) rows[j].add_force(pgs.lambda_n[j], collision_forces);
    Eigen::VectorXd dx = x_free;
    if (!rows.empty()) dx += k0_->solve(Eigen::VectorXd(jacobian_.transpose() * collision_forces));
    report.timings.corrective_s += seconds_since(t);

    const Positions dx_nodes = unflatten(dx);
    const double increment = dx_nodes.rowwise().norm().maxCoeff();
    // A step more than kMaxStepGrowth times the one before means the modified Newton
    // iteration has started to run away (K0 is far from the tangent of elements
    // crushed under a point load, issue 5): the solve ends with the positions before it.
    if (step > 1 && std::isfinite(increment) && increment > kMaxStepGrowth * previous_increment) {
      report.status = SolveStatus::kStoppedGrowing;
      report.message = "the step increment grew from " + std::to_string(previous_increment) + " mm to " +
                       std::to_string(increment) + " mm at step " + std::to_string(step) +
                       " (the steps started to run away); positions of step " + std::to_string(step - 1) + " kept";
      break;
    }
    if (!std::isfinite(increment) || increment > max_increment_mm) {
      report.status = SolveStatus::kDiverged;
      report.message = "the step increment (" + std::to_string(increment) + " mm) at step " + std::to_string(step) +
                       " is not finite or exceeds half the model size; positions of the previous step kept";
      break;
    }
    // Contacts re-detected every step can chatter (a pairing or a force at its bound
    // flipping side); when a step is not smaller than the one before, the following
    // ones are under-relaxed. The fixed point (dx = 0) is unchanged.
    if (step > 1 && increment > previous_increment) relaxation = std::max(0.5 * relaxation, kMinRelaxation);
    previous_increment = increment;
    report.last_increment_mm = relaxation * increment;
    report.relaxation = relaxation;
    previous_forces = keyed_forces(rows, pgs.lambda_n);
    result.rows = std::move(rows);
    result.lambda_n = pgs.lambda_n;
    x += relaxation * dx_nodes;
    if (report.last_increment_mm < parameters.solver.step_tolerance_mm) {
      report.status = SolveStatus::kConverged;
      report.message = "max nodal increment " + std::to_string(report.last_increment_mm) + " mm < " +
                       std::to_string(parameters.solver.step_tolerance_mm) + " mm after " + std::to_string(step) +
                       " steps";
      break;
    }
  }
  if (report.status == SolveStatus::kMaxSteps) {
    report.message = "stopped at solver.max_steps = " + std::to_string(parameters.solver.max_steps) +
                     " with max nodal increment " + std::to_string(report.last_increment_mm) + " mm";
  }

  // Per-kind statistics of the last step (linearized violations after its solve).
  for (std::size_t j = 0; j < result.rows.size(); ++j) {
    const ConstraintRow& row = result.rows[j];
    ConstraintKindStats& s = report.by_kind[static_cast<int>(row.kind)];
    const double delta = pgs.delta_mm[j], lambda = pgs.lambda_n[j];
    ++s.rows;
    if (row.is_unilateral()) {
      s.max_violation_mm = std::max(s.max_violation_mm, -delta);
      s.max_complementarity = std::max(s.max_complementarity, std::abs(lambda * delta));
    } else {
      const bool at_bound = row.is_bounded() && std::abs(lambda) >= row.upper_force_n * (1 - 1e-12);
      s.at_force_bound += at_bound;
      if (!at_bound) s.max_violation_mm = std::max(s.max_violation_mm, std::abs(delta));
    }
  }
  const ElementStateReport final_state = fem_.elastic_forces(x, f_el, rotations);
  report.inverted_elements = final_state.inverted_elements;
  report.degenerate_rotations = final_state.degenerate_rotations;
  result.node_positions_mm = x;
  result.collision_positions_mm = mapping_.apply(x);
  report.timings.total_s = seconds_since(start);
  return result;
}

}  // namespace brainshift
