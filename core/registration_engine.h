// The constraint-based registration of §4.4 and §6.2 on a patient brain model.
//
// Preop (constructor): K0 assembled and factorized (CHOLMOD), the collision vertices
// (brain surface, then MRA skeleton) attached to the tets (eq. 4-6), their compliance
// C = J K0^-1 J^T precomputed, the smooth dura surface built.
// Intraop (solve): repeated linearized static steps (§4.3, eq. 14). A step at state x:
//   1. free motion        x_free = K0^-1 b,  b = f_el(x) + f_ext            (§4.4.1)
//   2. collision detection at x: Omega, Psi, beta, Phi rows with their violations
//      delta(x); delta_free = delta + H J x_free                           (§4.4.2)
//      (beta rows act on the FE boundary nodes under the probe face, appended to the
//      collision vertices: constraint_detection.h, compliance.h ExtendedCompliance)
//   3. compliance         W = H C H^T, built lazily                         (§4.4.3)
//   4. constraint solving W lambda = delta - delta_free by a primal-dual active-set
//      method (core/active_set_solver.h)
//      with bilateral, unilateral and bounded rows                           (§4.4.4)
//   5. corrective motion  dx = x_free + K0^-1 J^T H^T lambda                 (§4.4.5)
// K0 stands in for the tangent K(x) in all three solves (the paper uses K0 in W only):
// a modified Newton iteration whose fixed point dx = 0 is the exact corotational
// equilibrium f_el(x) + f_ext + J^T H^T lambda = 0 with the constraints met, at two
// back-substitutions a step. Since dx = K0^-1 r(x, lambda), the out-of-balance force r
// of state x under the step's forces, measured in mm, is
//     residual(x) = max_i |dx_i|                                              (mm)
// and the violation at x is the largest |delta_j| (bilateral) or penetration -delta_j
// (unilateral) over the rows not at their force bound. Stopping test, at the state that
// is returned:
//     residual(x) < solver.step_tolerance_mm  and  violation(x) < solver.step_tolerance_mm.
// Contacts are detected at the start state and kept for the steps that follow
// (FrozenContacts: each row's vertices, weights and normal fixed, its violation
// delta_j = h_j . x - n_j . p_j taken at each state, the contact linearized as SOFA does
// once per time step). When those steps meet the stopping test the rows are detected
// anew at x; the solve goes on from them, at most solver.max_redetections times, then
// ends converged on the rows of the last detection, and the report gives the residual
// and violation of rows detected anew at the returned state (fresh_*): the contacts'
// linearization error. Re-detecting at every step does not settle: vessel pairings,
// probe triangles and dura projections switch and the steps chatter (measured on the
// ellipsoid phantom, issue 12: 1 of 3 cases converged in 20 steps, 3 of 3 this way).
// Re-detecting after convergence does not settle on colin27 either: at the registered
// state the eq. 24 window keeps 60% more vessel pairings, and the solve on them starts
// again from a residual of 5-13 mm (default suite: 4 of 12 converged within 60 steps
// with 2 redetections, 9 of 12 with none); so the default is none.
// Steps are taken as x <- x + alpha dx with Aitken's relaxation (Irons and Tuck 1969;
// the factor kept in [1/32, 1.5]: the stiffness of tets under the compression barrier is
// not in K0, and the step overshoots their modes),
// alpha halved by a line search (at most kMaxBacktracks times) while the trial state
// inverts more elements than x, halves its smallest volume ratio (the barrier's J_min
// when x is above it), or has a merit residual + violation more than twice x's.
// The report always describes the returned state: its rows, forces, filter counts,
// residual and violation.
// Statuses: converged (the test above), max_steps (solver.max_steps steps taken),
// stopped (no step length passed the line search), diverged (non-finite forces or a
// step longer than half the model). Only converged is a usable equilibrium.
// Each step's constraint solve starts from the previous step's forces (rows matched by
// kind and source), on frozen rows also from where the last solve ended (its guess of
// the rows at their bounds and its factor, core/active_set_solver.h). It stops at a
// tenth of the last residual (never below solver.pgs_tolerance_mm); the first one goes
// to solver.pgs_tolerance_mm, and the measurement of rows detected anew (fresh_*) to a
// tenth of solver.step_tolerance_mm.
// Where the active-set guesses cycle, projected Gauss-Seidel goes on, for at most
// solver.pgs_max_iterations sweeps.
// On frozen rows W = H C H^T is the same at every state: its columns are built once and
// serve all the steps on those rows.
//
// Frames: all positions in patient RAS mm; forces in N.
#pragma once

#include "core/barycentric_mapping.h"
#include "core/collision_models.h"
#include "core/compliance.h"
#include "core/constraint_detection.h"
#include "core/corotational_fem.h"
#include "core/parameters.h"
#include "core/pn_triangle_surface.h"
#include "core/sparse_cholesky.h"

#include <Eigen/Core>

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace brainshift {

// The patient model the engine works on.
struct BrainModel {
  TetMesh mesh;                     // FE mesh with per-tet materials
  std::vector<int> fixed_nodes;     // Dirichlet nodes (base of the brainstem)
  SurfaceMesh surface;              // brain-surface collision mesh, also the dura mesh
  VesselSkeleton vessels;           // preop MRA skeleton
  std::vector<int> omega_vertices;  // surface vertices sliding on falx / tentorium
  std::vector<int> psi_vertices;    // surface vertices kept inside the dura
  // Throws std::invalid_argument naming the offending index or set.
  void validate() const;
  // The collision vertices at rest, in the engine's order: surface vertices, then MRA points.
  Positions rest_collision_vertices_mm() const;
};

// Sets every tet's material from its label and the material parameters.
void apply_material_parameters(TetMesh& mesh, const MaterialParameters& material);

struct IntraopTargets {
  Positions footprint_mm;                      // probe footprint points (beta)
  Positions us_vessel_points_mm;               // US vessel skeleton points (Phi)
  Positions us_vessel_edge_normals;            // per US point, the unit normal into the sweep of an
                                               // edge that cuts its vessel, or 0 (one-sided rows,
                                               // core/constraint_detection.h); empty: none
  std::vector<int> deactivated_dura_vertices;  // craniotomy: no Omega/Psi there (§5.2.4)
  Eigen::VectorXd external_forces_n;           // #3N, or empty for none (eq. 7: none)
  Positions initial_positions_mm;              // #N x 3 start of the steps (a previous result), or empty: rest
};

// Only kConverged is an equilibrium; the others return the last state reached, described
// as it is (registration_engine.h header).
enum class SolveStatus { kConverged, kMaxSteps, kStopped, kDiverged };
std::string to_string(SolveStatus status);

struct ConstraintKindStats {
  int rows = 0;
  double max_violation_mm = 0;   // at the returned state, rows not at their force bound: bilateral
                                 // max |delta|, unilateral max penetration max(-delta, 0)
  double max_complementarity = 0;  // unilateral: max |lambda * delta| (N mm)
  int at_force_bound = 0;        // bounded rows with |lambda| = their bound (f_max, f_beta)
};

struct SolveTimings {
  double forces_s = 0, free_motion_s = 0, detection_s = 0, compliance_s = 0, constraint_solve_s = 0, corrective_s = 0,
         total_s = 0;
};

struct SolveReport {
  SolveStatus status = SolveStatus::kMaxSteps;
  std::string message;
  int steps = 0;                   // steps applied
  int line_search_backtracks = 0;  // trial step lengths rejected, summed over steps
  int rows_detected_at_step = 0;   // the step at whose state the rows in use were detected
  int redetections = 0;            // detections after the first (at most 2)
  double fresh_residual_mm = 0;    // residual and violation at the returned state with the rows
  double fresh_violation_mm = 0;   // detected there anew (the contacts' linearization error)
  // Constraint solves (core/active_set_solver.h), summed over every step evaluated:
  int active_set_iterations = 0;
  int factorizations = 0;          // of W_FF
  int pgs_fallbacks = 0;           // solves that Gauss-Seidel finished
  int pgs_sweeps = 0;              // of those
  int unconverged_constraint_solves = 0;  // ended above their tolerance
  int w_columns_built = 0;         // W columns formed
  // At the returned state (registration_engine.h header):
  double residual_mm = 0;          // max_i |K0^-1 r(x, lambda)|_i
  double violation_mm = 0;         // max violation of the rows not at their force bound
  double constraint_residual_mm = 0;  // natural-map residual of its constraint solve
  std::array<ConstraintKindStats, kConstraintKindCount> by_kind;  // indexed by ConstraintKind
  VesselFilterReport vessel_filter;
  ProbeFilterReport probe_filter;
  int inverted_elements = 0;
  int degenerate_rotations = 0;
  int barrier_elements = 0;        // tets under the compression barrier (solver.barrier_volume_ratio)
  double min_volume_ratio = 1;     // smallest V / V0 over the tets
  // Over the steps:
  double last_increment_mm = 0;     // max_i |alpha dx_i| of the last step applied
  double largest_increment_mm = 0;  // the largest of those over all steps
  double relaxation = 1.0;          // Aitken relaxation factor at the end
  SolveTimings timings;
  bool converged() const { return status == SolveStatus::kConverged; }
};

struct SolveResult {
  Positions node_positions_mm;       // #N x 3, deformed FE nodes
  Positions collision_positions_mm;  // #P x 3, deformed surface vertices then MRA points
  std::vector<ConstraintRow> rows;   // detected at the returned state; vertex P + s is FE node
  std::vector<int> probe_contact_nodes;  // probe_contact_nodes[s] (the beta rows' nodes)
  Eigen::VectorXd lambda_n;          // their forces
  SolveReport report;
};

struct PrecomputeTimings {
  double assembly_s = 0, factorization_s = 0, mapping_s = 0, compliance_s = 0, dura_surface_s = 0;
};

class RegistrationEngine {
 public:
  // Validates the model and precomputes everything the intraop solve needs.
  explicit RegistrationEngine(BrainModel model);
  // The same with the compliance C taken from a model bundle instead of recomputed
  // (K0 is still assembled and factorized: about a second on a 4 mm brain mesh).
  // Throws std::invalid_argument when its size does not match the collision vertices.
  RegistrationEngine(BrainModel model, Compliance precomputed);

  SolveResult solve(const IntraopTargets& targets, const Parameters& parameters) const;

  const BrainModel& model() const { return model_; }
  const CorotationalFem& fem() const { return fem_; }
  const BarycentricMapping& mapping() const { return mapping_; }
  const Compliance& compliance() const { return compliance_; }
  int collision_vertex_count() const { return mapping_.point_count(); }
  int vessel_vertex_offset() const { return static_cast<int>(model_.surface.vertices_mm.rows()); }
  const PrecomputeTimings& precompute_timings() const { return timings_; }

 private:
  RegistrationEngine(BrainModel model, Compliance* precomputed);  // nullptr: compute C
  struct StepSetup;       // what every step of one solve shares
  struct StepEvaluation;  // one linearized step at a state, before it is applied
  struct FrozenContacts;  // probe and vessel rows kept fixed for the last steps
  struct LineSearch;      // the step length accepted at a state, or why none was
  StepSetup make_setup(const IntraopTargets& targets, const Parameters& parameters) const;
  // The constraint solve starts from the forces of `previous` (rows matched by kind and source).
  // With `frozen`, the probe and vessel rows are those, their violations taken at x; else
  // they are detected at x.
  StepEvaluation evaluate_step(const Positions& x, const StepSetup& setup, const StepEvaluation* previous,
                               const FrozenContacts* frozen, double constraint_tolerance_mm, SolveReport& report) const;
  // The rows of `e`, detected at x, frozen (FrozenContacts).
  FrozenContacts freeze(const StepEvaluation& e, const Positions& x) const;
  // Tries x + alpha increment for alpha = 1, 1/2, ... on the frozen rows; accepts the first
  // that inverts no more elements than x, does not crush one (kMaxCrushing), and keeps the
  // merit residual + violation within kMaxMeritGrowth of x's.
  LineSearch line_search(const Positions& x, const Positions& increment, const StepEvaluation& current,
                         const FrozenContacts& frozen, const StepSetup& setup, double max_increment_mm,
                         double constraint_tolerance_mm, SolveReport& report) const;
  // Fills the report's and the result's description of the returned state x.
  void describe_returned_state(StepEvaluation current, const Positions& x, SolveResult& result) const;
  BrainModel model_;
  CorotationalFem fem_;
  PrecomputeTimings timings_;
  std::unique_ptr<SparseCholesky> k0_;
  BarycentricMapping mapping_;
  Eigen::SparseMatrix<double> jacobian_;
  Compliance compliance_;
  std::unique_ptr<PnTriangleSurface> dura_;
  Positions dura_normals_;  // rest outward vertex normals of the dura (#V x 3)
  Triangles boundary_faces_;  // of the FE mesh, where the probe rows act
};

}  // namespace brainshift
