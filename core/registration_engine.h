// The constraint-based registration of §4.4 and §6.2 on a patient brain model.
//
// Preop (constructor): K0 assembled and factorized (CHOLMOD), the collision vertices
// (brain surface, then MRA skeleton) attached to the tets (eq. 4-6), their compliance
// C = J K0^-1 J^T precomputed, the smooth dura surface built.
// Intraop (solve): repeated linearized static steps (§4.3, eq. 14). Each step:
//   1. free motion        x_free = K0^-1 b,  b = f_el(u) + f_ext            (§4.4.1)
//   2. collision detection on the current collision vertices: Omega, Psi, beta, Phi
//      rows with their violations; delta_free = delta + H J x_free         (§4.4.2)
//   3. compliance         W = H C H^T, built lazily                         (§4.4.3)
//   4. constraint solving W lambda = delta - delta_free by projected Gauss-Seidel
//      with bilateral, unilateral and bounded rows                           (§4.4.4)
//   5. corrective motion  dx = x_free + K0^-1 J^T H^T lambda                 (§4.4.5)
// until max_i |dx_i| < solver.step_tolerance_mm.
// K0 stands in for the step's tangent K(u) in all three solves (the paper uses K0 in W
// only): the steps are then a modified Newton iteration whose fixed point is still the
// exact corotational equilibrium f_el(u) + f_ext + J^T H^T lambda = 0 with the
// constraints met, and every step costs two back-substitutions, not a factorization.
// lambda of a step is the total constraint force (lambda^i = 0 at the start of each
// step, eq. 9), so f_max bounds the total force on each vessel row.
// Each step's Gauss-Seidel starts from the previous step's forces (rows matched by
// kind and source) and stops at a tenth of the last increment (inexact steps; never
// below solver.pgs_tolerance_mm). A step not smaller than the one before halves the
// relaxation of the following steps (down to 1/8): this damps contact chattering
// without moving the fixed point; a step more than twice the one before ends the solve
// with the positions before it (a local instability running away).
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
};

// Sets every tet's material from its label and the material parameters.
void apply_material_parameters(TetMesh& mesh, const MaterialParameters& material);

struct IntraopTargets {
  Positions footprint_mm;                      // probe footprint points (beta)
  Positions us_vessel_points_mm;               // US vessel skeleton points (Phi)
  std::vector<int> deactivated_dura_vertices;  // craniotomy: no Omega/Psi there (§5.2.4)
  Eigen::VectorXd external_forces_n;           // #3N, or empty for none (eq. 7: none)
  Positions initial_positions_mm;              // #N x 3 start of the steps (a previous result), or empty: rest
};

// kStoppedGrowing: a step grew past twice the one before; the positions before it are
// the result (a usable, not converged, solution).
enum class SolveStatus { kConverged, kMaxSteps, kStoppedGrowing, kDiverged };
std::string to_string(SolveStatus status);

struct ConstraintKindStats {
  int rows = 0;
  double max_violation_mm = 0;   // bilateral: max |delta|; unilateral: max penetration max(-delta, 0)
  double max_complementarity = 0;  // unilateral: max |lambda * delta| (N mm)
  int at_force_bound = 0;        // bounded rows with |lambda| = f_max
};

struct SolveTimings {
  double forces_s = 0, free_motion_s = 0, detection_s = 0, compliance_s = 0, pgs_s = 0, corrective_s = 0,
         total_s = 0;
};

struct SolveReport {
  SolveStatus status = SolveStatus::kMaxSteps;
  std::string message;
  int steps = 0;
  int pgs_iterations = 0;          // summed over steps
  int pgs_unconverged_steps = 0;   // steps whose PGS hit its iteration cap
  double pgs_residual_mm = 0;      // natural-map residual of the last step's PGS
  int pgs_columns_built = 0;       // W columns formed, summed over steps
  double last_increment_mm = 0;    // max_i |dx_i| of the last step (as applied)
  double relaxation = 1.0;         // step scaling in force at the end (1: none)
  std::array<ConstraintKindStats, kConstraintKindCount> by_kind;  // indexed by ConstraintKind
  VesselFilterReport vessel_filter;  // of the last step
  int inverted_elements = 0;       // at the final positions
  int degenerate_rotations = 0;
  SolveTimings timings;
  bool converged() const { return status == SolveStatus::kConverged; }
};

struct SolveResult {
  Positions node_positions_mm;       // #N x 3, deformed FE nodes
  Positions collision_positions_mm;  // #P x 3, deformed surface vertices then MRA points
  std::vector<ConstraintRow> rows;   // of the last step
  Eigen::VectorXd lambda_n;          // forces of the last step's rows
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
  BrainModel model_;
  CorotationalFem fem_;
  PrecomputeTimings timings_;
  std::unique_ptr<SparseCholesky> k0_;
  BarycentricMapping mapping_;
  Eigen::SparseMatrix<double> jacobian_;
  Compliance compliance_;
  std::unique_ptr<PnTriangleSurface> dura_;
};

}  // namespace brainshift
