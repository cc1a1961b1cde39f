#include "core/registration_engine.h"

#include "core/active_set_solver.h"
#include "core/contact_force_bound.h"
#include "core/rigid_icp.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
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

// Range of Aitken's relaxation factor. The floor lets the steps damp the modes that the
// K0 step overshoots: those of tets under the compression barrier, whose stiffness K0
// leaves out. Where Aitken's estimate falls below it, the steps go on at the floor. At
// 1/32, a solve continued from its own result (register --continue-from, s2 temporal left
// analytic a7) crept at the floor with a growing residual, 0.25 -> 0.57 mm over 50 steps,
// and stopped at max_steps; at 1/8 it converged in 45 steps, every other continuation of
// the 12 suite cases as before. The 24 solves from rest of the suite (two mesh seeds) all
// converged either way: on seed 1 in the same steps to the same results, on seed 2 in 9.7
// steps mean against 9.8, the same accuracy to 0.1 point. (At an earlier state, before
// the 2 mm facet distance, 1/8 had cycled in 4 of 48 suite solves.)
constexpr double kMinRelaxation = 1.0 / 8;
constexpr double kMaxRelaxation = 1.5;
// The line search rejects a trial state whose merit is more than this many times the
// current one (the modified Newton iteration is not monotone).
constexpr double kMaxMeritGrowth = 2.0;
// A trial state whose smallest volume ratio falls below this fraction of the current one
// (or of the barrier's J_min, when above it) is rejected: one K0 step leaves the barrier's
// stiffness out and could crush a tet the barrier then cannot reopen.
constexpr double kMaxCrushing = 0.5;
// Step-length halvings tried before the solve stops (alpha down to 1/16 of the relaxation).
constexpr int kMaxBacktracks = 4;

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

}  // namespace

Positions BrainModel::rest_collision_vertices_mm() const {
  Positions p(surface.vertices_mm.rows() + vessels.points_mm.rows(), 3);
  p << surface.vertices_mm, vessels.points_mm;
  return p;
}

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
    case SolveStatus::kStopped: return "stopped";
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
  mapping_ = BarycentricMapping(model_.mesh, model_.rest_collision_vertices_mm());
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
  dura_normals_ = vertex_normals(model_.surface);
  boundary_faces_ = boundary_faces(model_.mesh);
  timings_.dura_surface_s = seconds_since(t);
}

struct RegistrationEngine::StepSetup {
  std::vector<int> omega, psi;  // active dura vertices (the craniotomy opens the dura, §5.2.4)
  Positions footprint_mm, us_vessel_points_mm;
  Positions us_vessel_edge_normals;    // empty, or one row per US point (constraint_detection.h)
  Positions vessel_pairing_points_mm;  // the US points in the model's rest frame, or empty (constraint_detection.h)
  Eigen::Vector3d beam = Eigen::Vector3d::UnitZ();  // the probe face's normal into the brain
  ProbeRowOptions probe;
  double vessel_threshold_mm = 0, vessel_force_n = 0;
  double barrier_volume_ratio = 0;  // J_min of the compression barrier (core/corotational_fem.h)
  Eigen::VectorXd f_ext;        // #3N, N
  ActiveSetOptions constraint_solver;
};

struct RegistrationEngine::StepEvaluation {
  bool finite = true;              // elastic forces and the step finite
  std::vector<ConstraintRow> rows;
  std::shared_ptr<const ExtendedCompliance> compliance;  // over the rows' vertices (probe nodes appended)
  ActiveSetResult solution;  // of the constraint rows
  Eigen::VectorXd dx;              // #3N, the full step asked for at x
  double residual_mm = 0;          // max_i |dx_i| = max_i |K0^-1 r(x, lambda)|_i
  double violation_mm = 0;         // rows not at their force bound, at x
  VesselFilterReport vessel_filter;
  ProbeFilterReport probe_filter;
  ElementStateReport elements;
  double merit() const { return residual_mm + violation_mm; }
};

// The rows of one detection, fixed for the steps that follow it: sources, vertices,
// weights and normals; the violation at a state x is delta_j = h_j . x - offset_j with
// offset_j = n_j . p_j, the obstacle point along the normal (the contact linearized at
// the detection, as a time step of SOFA detects its contacts once).
struct RegistrationEngine::FrozenContacts {
  std::vector<ConstraintRow> rows;
  std::vector<double> offsets_mm;
  std::shared_ptr<const ExtendedCompliance> compliance;
  VesselFilterReport vessel_filter;
  ProbeFilterReport probe_filter;
  // W = H C H^T on these rows, made at the first step on them; its columns, built as the
  // constraint solver asks for them, serve every later step.
  mutable std::unique_ptr<DelassusOperator> delassus;
  mutable ActiveSetStart start;  // where the last solve on these rows ended
};

namespace {

// The collision positions followed by the probe's contact nodes (ExtendedCompliance order).
Positions extended_positions(const Positions& collision_x, const Positions& x, const std::vector<int>& nodes) {
  Positions out(collision_x.rows() + static_cast<Eigen::Index>(nodes.size()), 3);
  out.topRows(collision_x.rows()) = collision_x;
  for (std::size_t s = 0; s < nodes.size(); ++s) out.row(collision_x.rows() + s) = x.row(nodes[s]);
  return out;
}

void validate_targets(const IntraopTargets& targets, int node_count, int surface_count) {
  if (targets.external_forces_n.size() != 0 && targets.external_forces_n.size() != 3 * node_count) {
    throw std::invalid_argument("external forces have " + std::to_string(targets.external_forces_n.size()) +
                                " entries, expected 3 x " + std::to_string(node_count) + " nodes");
  }
  check_vertex_set(targets.deactivated_dura_vertices, surface_count, "deactivated dura vertex set");
  if (targets.initial_positions_mm.rows() != 0 &&
      (targets.initial_positions_mm.rows() != node_count || !targets.initial_positions_mm.allFinite())) {
    throw std::invalid_argument("initial positions have " + std::to_string(targets.initial_positions_mm.rows()) +
                                " rows (or non-finite values), expected " + std::to_string(node_count) +
                                " finite nodes");
  }
  if (!targets.footprint_mm.allFinite() || !targets.us_vessel_points_mm.allFinite() ||
      !targets.us_vessel_edge_normals.allFinite() || !targets.external_forces_n.allFinite()) {
    throw std::invalid_argument("intraop targets contain non-finite coordinates or forces");
  }
  if (targets.us_vessel_edge_normals.rows() != 0 &&
      targets.us_vessel_edge_normals.rows() != targets.us_vessel_points_mm.rows()) {
    throw std::invalid_argument("intraop targets: " + std::to_string(targets.us_vessel_edge_normals.rows()) +
                                " US vessel edge normals for " + std::to_string(targets.us_vessel_points_mm.rows()) +
                                " US vessel points");
  }
}

// The largest violation at the rows' state of the rows not at their force bound: |delta|
// for bilateral rows, the penetration max(-delta, 0) for unilateral ones.
double max_violation(const std::vector<ConstraintRow>& rows, const Eigen::VectorXd& lambda) {
  double v = 0;
  for (std::size_t j = 0; j < rows.size(); ++j) {
    if (rows[j].at_force_bound(lambda[j])) continue;
    v = std::max(v, rows[j].is_unilateral() ? -rows[j].violation_mm : std::abs(rows[j].violation_mm));
  }
  return v;
}

// Per-kind statistics of the rows at their own state with their forces.
std::array<ConstraintKindStats, kConstraintKindCount> kind_statistics(const std::vector<ConstraintRow>& rows,
                                                                      const Eigen::VectorXd& lambda) {
  std::array<ConstraintKindStats, kConstraintKindCount> by_kind{};
  for (std::size_t j = 0; j < rows.size(); ++j) {
    const ConstraintRow& row = rows[j];
    ConstraintKindStats& s = by_kind[static_cast<int>(row.kind)];
    const double delta = row.violation_mm;
    ++s.rows;
    const bool at_bound = row.at_force_bound(lambda[j]);
    s.at_force_bound += at_bound;
    if (row.is_unilateral()) s.max_complementarity = std::max(s.max_complementarity, std::abs(lambda[j] * delta));
    if (!at_bound) s.max_violation_mm = std::max(s.max_violation_mm, row.is_unilateral() ? -delta : std::abs(delta));
  }
  return by_kind;
}

}  // namespace

RegistrationEngine::StepSetup RegistrationEngine::make_setup(const IntraopTargets& targets,
                                                             const Parameters& parameters) const {
  const int n = model_.mesh.node_count();
  StepSetup setup;
  const std::set<int> open(targets.deactivated_dura_vertices.begin(), targets.deactivated_dura_vertices.end());
  for (int v : model_.omega_vertices) if (!open.count(v)) setup.omega.push_back(v);
  for (int v : model_.psi_vertices) if (!open.count(v)) setup.psi.push_back(v);
  // The probe beam at each footprint point, fixed for the solve (constraint_detection.h).
  const Eigen::Vector3d interior = model_.mesh.rest_positions_mm.colwise().mean().transpose();
  const auto& cp = parameters.constraints;
  // An ablation (constraints.probe_rows / vessel_rows = 0) leaves a kind of row out.
  setup.footprint_mm = cp.probe_rows ? targets.footprint_mm : Positions(0, 3);
  if (setup.footprint_mm.rows() > 0) setup.beam = probe_face_normal(setup.footprint_mm, interior);
  setup.us_vessel_points_mm = cp.vessel_rows ? targets.us_vessel_points_mm : Positions(0, 3);
  setup.us_vessel_edge_normals = cp.vessel_rows ? targets.us_vessel_edge_normals : Positions(0, 3);
  if (cp.vessel_pairing == 1 && setup.us_vessel_points_mm.rows() >= 3 && model_.vessels.edges.rows() > 0) {
    // The rigid vessel fit of the baseline (core/rigid_icp.h): US frame -> model rest frame.
    const IcpResult fit = trimmed_icp(setup.us_vessel_points_mm, closest_on_curves(model_.vessels));
    setup.vessel_pairing_points_mm = fit.transform.apply(setup.us_vessel_points_mm);
  }
  const auto& mp = parameters.material;
  setup.probe.spacing_mm = cp.footprint_decimation_mm;
  setup.probe.patch_force_bound_n = contact_force_bound_n(mp.youngs_modulus_brain_n_per_mm2, mp.poisson_ratio,
                                                          cp.footprint_decimation_mm, cp.probe_max_indentation_mm);
  setup.probe.outlier_threshold_mm = cp.outlier_threshold_mm;
  setup.probe.face_roughness_limit_mm = cp.probe_face_roughness_mm;
  setup.probe.search_radius_mm = 2 * cp.probe_max_indentation_mm + cp.footprint_decimation_mm;
  setup.vessel_threshold_mm = cp.outlier_threshold_mm;
  // f_max given, or derived: a vessel row may drag the patch of one vessel step, inside the
  // tissue, by at most the outlier distance d_t (core/contact_force_bound.h).
  setup.vessel_force_n = cp.max_vessel_force_n > 0
                             ? cp.max_vessel_force_n
                             : inclusion_force_bound_n(mp.youngs_modulus_brain_n_per_mm2, mp.poisson_ratio,
                                                       cp.vessel_decimation_mm, cp.outlier_threshold_mm);
  setup.f_ext = targets.external_forces_n.size() ? targets.external_forces_n : Eigen::VectorXd::Zero(3 * n);
  setup.constraint_solver.fallback_sweeps = parameters.solver.pgs_max_iterations;
  setup.barrier_volume_ratio = parameters.solver.barrier_volume_ratio;
  return setup;
}

RegistrationEngine::StepEvaluation RegistrationEngine::evaluate_step(const Positions& x, const StepSetup& setup,
                                                                     const StepEvaluation* previous,
                                                                     const FrozenContacts* frozen,
                                                                     double constraint_tolerance_mm,
                                                                     SolveReport& report) const {
  const int surface_count = static_cast<int>(model_.surface.vertices_mm.rows());
  StepEvaluation e;
  auto t = Clock::now();
  Eigen::VectorXd f_el;
  std::vector<Eigen::Matrix3d> rotations;
  e.elements = fem_.elastic_forces(x, f_el, rotations, setup.barrier_volume_ratio);
  report.timings.forces_s += seconds_since(t);
  if (!e.elements.finite) {
    e.finite = false;
    return e;
  }

  t = Clock::now();
  const Eigen::VectorXd x_free = k0_->solve(Eigen::VectorXd(f_el + setup.f_ext));
  report.timings.free_motion_s += seconds_since(t);

  t = Clock::now();
  const Positions collision_x = mapping_.apply(x);
  if (frozen) {
    e.rows = frozen->rows;
    e.compliance = frozen->compliance;
    e.probe_filter = frozen->probe_filter;
    e.vessel_filter = frozen->vessel_filter;
    const Eigen::VectorXd flat = flatten(extended_positions(collision_x, x, e.compliance->nodes()));
    for (std::size_t j = 0; j < e.rows.size(); ++j) e.rows[j].violation_mm = e.rows[j].dot(flat) - frozen->offsets_mm[j];
  } else {
    const Positions surface_x = collision_x.topRows(surface_count);
    const Positions vessels_x = collision_x.bottomRows(collision_x.rows() - surface_count);
    detect_dura_contacts(*dura_, dura_normals_, surface_x, setup.omega, ConstraintKind::kDuraBilateral, e.rows);
    detect_dura_contacts(*dura_, dura_normals_, surface_x, setup.psi, ConstraintKind::kDuraUnilateral, e.rows);
    std::vector<int> probe_nodes;
    e.probe_filter = detect_probe_contacts(boundary_faces_, x, setup.footprint_mm, setup.beam, setup.probe,
                                           collision_x.rows(), probe_nodes, e.rows);
    e.vessel_filter = detect_vessel_contacts(model_.vessels, vessels_x, surface_count, setup.us_vessel_points_mm,
                                             setup.us_vessel_edge_normals, setup.vessel_pairing_points_mm,
                                             setup.vessel_threshold_mm, setup.vessel_force_n, e.rows);
    report.timings.detection_s += seconds_since(t);
    t = Clock::now();
    // The probe nodes' compliance, kept while the detected node set stays the same, else
    // solved for the nodes the previous one does not hold.
    const ExtendedCompliance* held = previous && previous->compliance ? previous->compliance.get() : nullptr;
    e.compliance = held && held->nodes() == probe_nodes
                       ? previous->compliance
                       : std::make_shared<const ExtendedCompliance>(compliance_, *k0_, jacobian_, probe_nodes,
                                                                    setup.beam, held);
    report.timings.compliance_s += seconds_since(t);
    t = Clock::now();
  }
  const std::vector<int>& probe_nodes = e.compliance->nodes();
  Eigen::VectorXd collision_free(3 * e.compliance->vertex_count());
  collision_free.head(jacobian_.rows()) = jacobian_ * x_free;
  for (std::size_t s = 0; s < probe_nodes.size(); ++s) {
    collision_free.segment<3>(jacobian_.rows() + 3 * s) = x_free.segment<3>(3 * probe_nodes[s]);
  }
  Eigen::VectorXd delta_free(e.rows.size());
  for (std::size_t j = 0; j < e.rows.size(); ++j) delta_free[j] = e.rows[j].violation_mm + e.rows[j].dot(collision_free);
  report.timings.detection_s += seconds_since(t);

  t = Clock::now();
  // W depends on the rows' vertices, weights and normals only: on frozen rows it is the
  // same at every state, and its columns are kept from step to step.
  std::unique_ptr<DelassusOperator> detected_w;
  if (frozen && !frozen->delassus) {
    frozen->delassus = std::make_unique<DelassusOperator>(*e.compliance, frozen->rows);
  }
  if (!frozen) detected_w = std::make_unique<DelassusOperator>(*e.compliance, e.rows);
  DelassusOperator& w = frozen ? *frozen->delassus : *detected_w;
  const int columns_before = w.columns_built();
  report.timings.compliance_s += seconds_since(t);
  t = Clock::now();
  ActiveSetOptions options = setup.constraint_solver;
  options.tolerance_mm = constraint_tolerance_mm;
  const Eigen::VectorXd initial_lambda =
      previous ? warm_start(keyed_forces(previous->rows, previous->solution.lambda_n), e.rows) : Eigen::VectorXd();
  e.solution = solve_active_set(w, e.rows, delta_free, options, initial_lambda, frozen ? &frozen->start : nullptr);
  report.timings.constraint_solve_s += seconds_since(t);
  report.active_set_iterations += e.solution.iterations;
  report.factorizations += e.solution.factorizations;
  report.pgs_fallbacks += e.solution.fell_back;
  report.pgs_sweeps += e.solution.sweeps;
  report.unconverged_constraint_solves += !e.solution.converged;
  report.w_columns_built += w.columns_built() - columns_before;

  t = Clock::now();
  Eigen::VectorXd collision_forces = Eigen::VectorXd::Zero(collision_free.size());
  for (std::size_t j = 0; j < e.rows.size(); ++j) e.rows[j].add_force(e.solution.lambda_n[j], collision_forces);
  e.dx = x_free;
  if (!e.rows.empty()) {
    Eigen::VectorXd nodal_forces = jacobian_.transpose() * collision_forces.head(jacobian_.rows());
    for (std::size_t s = 0; s < probe_nodes.size(); ++s) {
      nodal_forces.segment<3>(3 * probe_nodes[s]) += collision_forces.segment<3>(jacobian_.rows() + 3 * s);
    }
    e.dx += k0_->solve(nodal_forces);
  }
  report.timings.corrective_s += seconds_since(t);
  e.residual_mm = unflatten(e.dx).rowwise().norm().maxCoeff();
  e.finite = std::isfinite(e.residual_mm);
  e.violation_mm = max_violation(e.rows, e.solution.lambda_n);
  return e;
}

RegistrationEngine::FrozenContacts RegistrationEngine::freeze(const StepEvaluation& e, const Positions& x) const {
  FrozenContacts f;
  if (!e.compliance) return f;  // not finite: the solve stops as diverged
  const Eigen::VectorXd flat = flatten(extended_positions(mapping_.apply(x), x, e.compliance->nodes()));
  f.compliance = e.compliance;
  for (const ConstraintRow& row : e.rows) {
    f.rows.push_back(row);
    f.offsets_mm.push_back(row.dot(flat) - row.violation_mm);
  }
  f.probe_filter = e.probe_filter;
  f.vessel_filter = e.vessel_filter;
  return f;
}

struct RegistrationEngine::LineSearch {
  bool accepted = false;
  bool diverged = false;     // the last rejection was a non-finite state or an overlong step
  std::string rejection;     // why the last trial length was refused
  double alpha = 0;          // the accepted fraction of the increment
  double increment_mm = 0;   // its largest nodal length
  Positions x;               // the accepted state
  StepEvaluation evaluation;  // at it, on the frozen rows
};

RegistrationEngine::LineSearch RegistrationEngine::line_search(const Positions& x, const Positions& increment,
                                                               const StepEvaluation& current,
                                                               const FrozenContacts& frozen, const StepSetup& setup,
                                                               double max_increment_mm, double constraint_tolerance_mm,
                                                               SolveReport& report) const {
  LineSearch out;
  const double full_mm = increment.rowwise().norm().maxCoeff();
  double alpha = 1.0;
  for (int attempt = 0; attempt <= kMaxBacktracks; ++attempt, alpha *= 0.5) {
    const double increment_mm = alpha * full_mm;
    if (increment_mm > max_increment_mm) {
      out.rejection = "a step of " + std::to_string(increment_mm) + " mm exceeds half the model size";
      out.diverged = true;
      ++report.line_search_backtracks;
      continue;
    }
    const Positions trial_x = x + alpha * increment;
    StepEvaluation trial = evaluate_step(trial_x, setup, &current, &frozen, constraint_tolerance_mm, report);
    out.diverged = !trial.finite;
    if (!trial.finite) {
      out.rejection = "the forces are not finite after a step of " + std::to_string(increment_mm) + " mm";
    } else if (trial.elements.inverted_elements > current.elements.inverted_elements) {
      out.rejection = "a step of " + std::to_string(increment_mm) + " mm inverts " +
                      std::to_string(trial.elements.inverted_elements - current.elements.inverted_elements) +
                      " more elements";
    } else if (setup.barrier_volume_ratio > 0 &&
               trial.elements.min_volume_ratio <
                   kMaxCrushing * std::min(current.elements.min_volume_ratio, setup.barrier_volume_ratio)) {
      out.rejection = "a step of " + std::to_string(increment_mm) + " mm compresses an element to V / V0 = " +
                      std::to_string(trial.elements.min_volume_ratio) + " from " +
                      std::to_string(current.elements.min_volume_ratio);
    } else if (trial.merit() > kMaxMeritGrowth * current.merit()) {
      out.rejection = "a step of " + std::to_string(increment_mm) + " mm raises the residual + violation from " +
                      std::to_string(current.merit()) + " to " + std::to_string(trial.merit()) + " mm";
    } else {
      out.accepted = true;
      out.alpha = alpha;
      out.increment_mm = increment_mm;
      out.x = trial_x;
      out.evaluation = std::move(trial);
      return out;
    }
    ++report.line_search_backtracks;
  }
  return out;
}

void RegistrationEngine::describe_returned_state(StepEvaluation current, const Positions& x,
                                                 SolveResult& result) const {
  SolveReport& report = result.report;
  report.residual_mm = current.residual_mm;
  report.violation_mm = current.violation_mm;
  report.constraint_residual_mm = current.solution.residual_mm;
  report.vessel_filter = current.vessel_filter;
  report.probe_filter = current.probe_filter;
  if (current.finite) report.by_kind = kind_statistics(current.rows, current.solution.lambda_n);
  report.inverted_elements = current.elements.inverted_elements;
  report.degenerate_rotations = current.elements.degenerate_rotations;
  report.barrier_elements = current.elements.barrier_elements;
  report.min_volume_ratio = current.elements.min_volume_ratio;
  result.rows = std::move(current.rows);
  if (current.compliance) result.probe_contact_nodes = current.compliance->nodes();
  result.lambda_n = current.solution.lambda_n;
  result.node_positions_mm = x;
  result.collision_positions_mm = mapping_.apply(x);
}

SolveResult RegistrationEngine::solve(const IntraopTargets& targets, const Parameters& parameters) const {
  parameters.validate();
  const auto start = Clock::now();
  validate_targets(targets, model_.mesh.node_count(), static_cast<int>(model_.surface.vertices_mm.rows()));
  const StepSetup setup = make_setup(targets, parameters);
  const double tolerance_mm = parameters.solver.step_tolerance_mm;
  const double constraint_floor_mm = parameters.solver.pgs_tolerance_mm;
  // No step of a brain-shift registration moves a node by half the model's size.
  const double max_increment_mm =
      0.5 * (model_.mesh.rest_positions_mm.colwise().maxCoeff() - model_.mesh.rest_positions_mm.colwise().minCoeff()).norm();

  SolveResult result;
  SolveReport& report = result.report;
  Positions x = targets.initial_positions_mm.rows() ? targets.initial_positions_mm : model_.mesh.rest_positions_mm;
  const auto passes = [&](const StepEvaluation& e) {
    return e.finite && e.residual_mm < tolerance_mm && e.violation_mm < tolerance_mm;
  };
  const auto describe = [](const StepEvaluation& e) {
    return "residual " + std::to_string(e.residual_mm) + " mm and violation " + std::to_string(e.violation_mm) + " mm";
  };
  // Rows detected anew at a converged state are measured (fresh_*) to a tenth of the
  // tolerance they are compared with; a solve that goes on from them refines them.
  const double fresh_constraint_tolerance_mm = std::max(constraint_floor_mm, 0.1 * tolerance_mm);
  StepEvaluation current = evaluate_step(x, setup, nullptr, nullptr, constraint_floor_mm, report);
  FrozenContacts frozen = freeze(current, x);
  bool current_is_fresh = true;  // current's rows were detected at x
  double relaxation = 1.0;
  const auto stop = [&](SolveStatus status, const std::string& message) {
    report.status = status;
    report.message = message;
  };
  for (;;) {
    if (!current.finite) {
      stop(SolveStatus::kDiverged, "the elastic forces or the step are not finite at the state of step " +
                                       std::to_string(report.steps));
      break;
    }
    if (passes(current) && !current_is_fresh) {
      // Converged on the frozen rows: detect them anew at x.
      StepEvaluation fresh = evaluate_step(x, setup, &current, nullptr, fresh_constraint_tolerance_mm, report);
      report.fresh_residual_mm = fresh.residual_mm;
      report.fresh_violation_mm = fresh.violation_mm;
      if (!passes(fresh) && report.redetections == parameters.solver.max_redetections) {
        stop(SolveStatus::kConverged,
             describe(current) + " < " + std::to_string(tolerance_mm) + " mm after " + std::to_string(report.steps) +
                 " steps, on the contact rows detected at step " + std::to_string(report.rows_detected_at_step) +
                 "; detected anew they leave " + describe(fresh));
        break;
      }
      current = std::move(fresh);
      frozen = freeze(current, x);
      current_is_fresh = true;
      report.rows_detected_at_step = report.steps;
      ++report.redetections;
      relaxation = 1.0;
      continue;
    }
    if (passes(current)) {
      stop(SolveStatus::kConverged, describe(current) + " < " + std::to_string(tolerance_mm) + " mm after " +
                                        std::to_string(report.steps) + " steps, rows detected at the returned state");
      break;
    }
    if (report.steps == parameters.solver.max_steps) {
      stop(SolveStatus::kMaxSteps,
           "stopped at solver.max_steps = " + std::to_string(report.steps) + " with " + describe(current));
      break;
    }
    // A trial's constraint solve stops at a hundredth of the current residual. At a tenth,
    // its forces' error showed in the merit: on the ellipsoid phantom (2 mm facet distance,
    // tolerance 0.01 mm) a step of 0.0005 mm raised it from 0.012 to 0.028 mm and the solve
    // stopped; at a hundredth it converged in 5 steps, and the colin27 suite took 7.3
    // steps mean instead of 8.0, with the same accuracy.
    LineSearch step = line_search(x, relaxation * unflatten(current.dx), current, frozen, setup, max_increment_mm,
                                  std::max(constraint_floor_mm, 0.01 * current.residual_mm), report);
    if (!step.accepted) {
      stop(step.diverged ? SolveStatus::kDiverged : SolveStatus::kStopped,
           "no step length accepted at step " + std::to_string(report.steps + 1) + " (" + step.rejection +
               "); the state of step " + std::to_string(report.steps) + " is returned with " + describe(current));
      break;
    }
    // Aitken's relaxation of the fixed-point iteration x <- x + a dx(x) (Irons and Tuck
    // 1969): a' = -a (r0 . (r1 - r0)) / |r1 - r0|^2 with r = dx, a the length applied.
    const Eigen::VectorXd change = step.evaluation.dx - current.dx;
    if (change.squaredNorm() > 0) {
      relaxation = std::clamp(-step.alpha * relaxation * current.dx.dot(change) / change.squaredNorm(),
                              kMinRelaxation, kMaxRelaxation);
    }
    x = std::move(step.x);
    current = std::move(step.evaluation);
    current_is_fresh = false;
    ++report.steps;
    report.last_increment_mm = step.increment_mm;
    report.largest_increment_mm = std::max(report.largest_increment_mm, step.increment_mm);
  }
  report.relaxation = relaxation;
  if (!current_is_fresh && current.finite && report.status != SolveStatus::kConverged) {
    // How far the frozen rows are from the rows detected anew at the returned state.
    const StepEvaluation fresh = evaluate_step(x, setup, &current, nullptr, fresh_constraint_tolerance_mm, report);
    report.fresh_residual_mm = fresh.residual_mm;
    report.fresh_violation_mm = fresh.violation_mm;
  } else if (current_is_fresh) {
    report.fresh_residual_mm = current.residual_mm;
    report.fresh_violation_mm = current.violation_mm;
  }
  // The report describes the returned state x: its rows, forces, filters and residual.
  describe_returned_state(std::move(current), x, result);
  report.timings.total_s = seconds_since(start);
  return result;
}

}  // namespace brainshift
