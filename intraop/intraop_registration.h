// The intraoperative registration (Morin et al. 2017 §5.2.4, §6.2; DESIGN.md §2) from the
// extracted, decimated US data to the deformed brain model, by one of two methods:
//  - biomechanical (the product): craniotomy localization, then the constraint-based
//    solve with Phi (US vessels -> MRA skeleton), beta (footprint), Omega and Psi (dura);
//  - rigid (the baseline, Reinertsen et al. 2014): trimmed ICP of the US vessel points to
//    the MRA skeleton; the model moves by the inverse rigid motion.
// Beyond the paper (§8.1.1 patient 3, §9.2): a rigid pre-alignment moves the US data, not
// the model, onto the model (vessels to the MRA skeleton, or the footprint to the brain
// surface), so that the precomputed compliance stays valid; its inverse is composed into
// the result, so node positions are always in the intraop (US) frame. It runs when
// intraop.rigid_prealign asks: never, always, or (the default) when a localization error is
// suspected: the probe footprint lies more than intraop.footprint_outside_limit_mm outside
// the preop brain surface (median), where the brain cannot be. Only an error that lifts the
// probe shows so: one that lowers it or slides it along the surface looks like brain shift.
// Following the data rigidly is right when the patient registration is off (the tracked
// tools share the US frame) and wrong when the probe calibration is.
// Graceful degradation: too few vessel points, a suspected localization error, a solve that
// does not converge or leaves inverted elements are reported as warnings; a solve that diverges is redone without the
// probe rows (beta), and if that diverges too the preop model is returned unchanged. The
// result's solve.status says whether it is an equilibrium: callers refuse to present an
// unconverged result as a correction (brainshift register, the daemon's pipeline).
// Positions in patient RAS mm; times in s.
#pragma once

#include "core/geometry.h"
#include "core/parameters.h"
#include "core/registration_engine.h"
#include "core/rigid_icp.h"
#include "intraop/craniotomy.h"

#include <string>
#include <vector>

namespace brainshift {

enum class RegistrationMethod { kBiomechanical, kRigid };

// intraop.rigid_prealign: when the US data are rigidly pre-aligned to the model.
inline constexpr int kPrealignNever = 0;
inline constexpr int kPrealignAlways = 1;
inline constexpr int kPrealignWhenSuspected = 2;  // a footprint outside the brain surface
std::string to_string(RegistrationMethod method);
// "biomechanical" or "rigid"; throws std::invalid_argument naming the text otherwise.
RegistrationMethod registration_method_from_string(const std::string& text);

// US data in the intraop RAS frame, as extraction (intraop/us_extraction.h) gives it.
struct UsData {
  Positions vessel_points_mm;     // decimated US vessel skeleton points (Phi)
  Positions vessel_edge_normals;  // per vessel point: the sweep edge's unit normal into the sweep where
                                  // the edge cuts the point's vessel (its axis at or beyond the point
                                  // across the edge, imaging/sweep_edge.h), a 0 row elsewhere; empty: none
  Positions footprint_mm;         // decimated probe footprint points (beta)
  Positions footprint_dense_mm;   // the footprint before decimation (craniotomy ICP)
};

struct TimedStage {
  std::string name;
  double seconds = 0;
  std::string summary;
};

struct IntraopResult {
  RegistrationMethod method = RegistrationMethod::kBiomechanical;
  Positions node_positions_mm;        // deformed FE nodes, intraop frame (#N x 3)
  Positions collision_positions_mm;   // deformed surface vertices then MRA points, intraop frame
  RigidTransform prealignment;        // US data -> model frame (identity when not pre-aligned)
  RigidTransform rigid;               // rigid method: preop -> intraop motion of the model
  IcpResult vessel_icp;               // rigid method (and pre-alignment): US vessels -> MRA skeleton
  Craniotomy craniotomy;              // biomechanical method
  SolveReport solve;                  // biomechanical method
  bool dropped_probe_rows = false;    // the solve diverged with beta rows and was redone without them
  bool fell_back_to_preop = false;    // the biomechanical solve diverged: no correction returned
  bool too_sparse = false;            // fewer than intraop.min_vessel_points vessel points
  double footprint_elevation_mm = 0;    // the footprint's median signed distance from the preop brain
                                        // surface as measured (before any pre-alignment), > 0 outside
  bool localization_suspected = false;  // footprint_elevation_mm > intraop.footprint_outside_limit_mm
  bool prealigned = false;              // the data were pre-aligned (intraop.rigid_prealign)
  std::vector<std::string> warnings;  // human-readable, one per problem
  std::vector<TimedStage> stages;
};

// A footprint farther than this from the brain surface (mean, as measured; after the
// pre-alignment too at intraop.rigid_prealign = 1) means the US volumes are not where the
// model is (a failed patient registration, the wrong case): the registration is refused
// rather than driven by data that cannot match.
inline constexpr double kMaxFootprintDistanceMm = 25.0;

// initial_positions_mm: deformed nodes (#N x 3, intraop frame) of a previous result of the
// same case to start from (the console's "continue"), or empty to start from the preop
// model. Throws std::invalid_argument when the data cannot drive the method (fewer than 3
// vessel points for rigid, fewer than 3 footprint points for the craniotomy, a footprint
// outside the model).
IntraopResult register_intraop(const RegistrationEngine& engine, const UsData& data, const Parameters& parameters,
                               RegistrationMethod method, const Positions& initial_positions_mm = Positions());

}  // namespace brainshift
