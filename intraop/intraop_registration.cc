#include "intraop/intraop_registration.h"

#include <algorithm>
#include <chrono>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

using Clock = std::chrono::steady_clock;

IcpResult vessel_icp(const RegistrationEngine& engine, const Positions& vessel_points_mm) {
  if (vessel_points_mm.rows() < 3) {
    throw std::invalid_argument("rigid vessel registration needs at least 3 US vessel points, got " +
                                std::to_string(vessel_points_mm.rows()));
  }
  return trimmed_icp(vessel_points_mm, closest_on_curves(engine.model().vessels));
}

// The model moved rigidly by `motion` (preop -> intraop).
void move_rigidly(const RegistrationEngine& engine, const RigidTransform& motion, IntraopResult& r) {
  r.node_positions_mm = motion.apply(engine.model().mesh.rest_positions_mm);
  r.collision_positions_mm = motion.apply(engine.model().rest_collision_vertices_mm());
}

class Stopwatch {
 public:
  explicit Stopwatch(IntraopResult& r) : r_(r), start_(Clock::now()) {}
  void end(const std::string& name, const std::string& summary) {
    const auto now = Clock::now();
    r_.stages.push_back({name, std::chrono::duration<double>(now - start_).count(), summary});
    start_ = now;
  }

 private:
  IntraopResult& r_;
  Clock::time_point start_;
};

}  // namespace

std::string to_string(RegistrationMethod method) {
  return method == RegistrationMethod::kRigid ? "rigid" : "biomechanical";
}

RegistrationMethod registration_method_from_string(const std::string& text) {
  if (text == "biomechanical") return RegistrationMethod::kBiomechanical;
  if (text == "rigid") return RegistrationMethod::kRigid;
  throw std::invalid_argument("unknown registration method '" + text + "' (known: biomechanical, rigid)");
}

IntraopResult register_intraop(const RegistrationEngine& engine, const UsData& data, const Parameters& parameters,
                               RegistrationMethod method, const Positions& initial_positions_mm) {
  parameters.validate();
  IntraopResult r;
  r.method = method;
  Stopwatch watch(r);
  const int vessel_points = static_cast<int>(data.vessel_points_mm.rows());
  if (vessel_points < parameters.intraop.min_vessel_points) {
    r.too_sparse = true;
    r.warnings.push_back("only " + std::to_string(vessel_points) + " US vessel points after decimation (fewer than " +
                         "intraop.min_vessel_points = " + std::to_string(parameters.intraop.min_vessel_points) +
                         "): too sparse to trust the vessel correction");
  }

  if (method == RegistrationMethod::kRigid) {
    r.vessel_icp = vessel_icp(engine, data.vessel_points_mm);
    r.rigid = r.vessel_icp.transform.inverse();
    move_rigidly(engine, r.rigid, r);
    std::ostringstream s;
    s << "trimmed ICP of " << vessel_points << " US vessel points to the MRA skeleton: LTS ratio "
      << r.vessel_icp.lts_ratio << ", mean distance " << r.vessel_icp.mean_distance_all_mm << " mm";
    watch.end("rigid", s.str());
    return r;
  }

  // Where the footprint lies against the preop brain surface, as measured: more than
  // intraop.footprint_outside_limit_mm outside it, the data are likely mislocated.
  const SurfaceMesh& surface = engine.model().surface;
  const double margin_mm = parameters.intraop.craniotomy_margin_mm;
  const auto refuse_if_far = [](const Craniotomy& c) {
    if (c.footprint_distance_mm > kMaxFootprintDistanceMm) {
      throw std::invalid_argument("the probe footprint lies " + std::to_string(c.footprint_distance_mm) +
                                  " mm (mean) from the model's brain surface: the US volumes are outside the model "
                                  "(check the case and the tracking; intraop.rigid_prealign=1 pre-aligns them "
                                  "regardless)");
    }
  };
  const int prealign = parameters.intraop.rigid_prealign;
  r.craniotomy = locate_craniotomy(data.footprint_dense_mm, surface, margin_mm);
  // Data this far away are the wrong case or a failed patient registration, not an error
  // to pre-align away unasked.
  if (prealign != kPrealignAlways) refuse_if_far(r.craniotomy);
  r.footprint_elevation_mm = r.craniotomy.footprint_elevation_mm;
  r.localization_suspected = r.footprint_elevation_mm > parameters.intraop.footprint_outside_limit_mm;
  r.prealigned = prealign == kPrealignAlways || (prealign == kPrealignWhenSuspected && r.localization_suspected);
  if (r.localization_suspected) {
    std::ostringstream s;
    s << "the probe footprint lies " << r.footprint_elevation_mm
      << " mm outside the preop brain surface (median; intraop.footprint_outside_limit_mm = "
      << parameters.intraop.footprint_outside_limit_mm
      << " mm): the brain does not rise that far out of the craniotomy, so the US data are likely mislocated "
         "(tracking, probe calibration or patient registration); "
      << (r.prealigned ? "they were rigidly pre-aligned to the model first and the result follows them rigidly: right "
                       "for a patient registration error, wrong for a probe calibration error"
                     : "the result follows them (intraop.rigid_prealign = 0)");
    r.warnings.push_back(s.str());
  }

  // Pre-alignment of the data onto the model (vessels if there are enough of them, else
  // the footprint onto the brain surface).
  UsData aligned = data;
  if (r.prealigned) {
    std::ostringstream s;
    if (vessel_points >= std::max(3, parameters.intraop.min_vessel_points)) {
      r.vessel_icp = vessel_icp(engine, data.vessel_points_mm);
      r.prealignment = r.vessel_icp.transform;
      s << "US vessels to the MRA skeleton, mean distance " << r.vessel_icp.mean_distance_all_mm << " mm";
    } else {
      r.prealignment = r.craniotomy.footprint_to_surface.transform;  // the ICP of the footprint as measured
      s << "footprint to the brain surface (too few vessel points)";
    }
    aligned.vessel_points_mm = r.prealignment.apply(data.vessel_points_mm);
    if (data.vessel_edge_normals.rows() != 0)  // directions turn with the data
      aligned.vessel_edge_normals = data.vessel_edge_normals * r.prealignment.rotation.transpose();
    aligned.footprint_mm = r.prealignment.apply(data.footprint_mm);
    aligned.footprint_dense_mm = r.prealignment.apply(data.footprint_dense_mm);
    s << "; translation " << r.prealignment.translation_mm.norm() << " mm";
    watch.end("prealign", s.str());
    r.craniotomy = locate_craniotomy(aligned.footprint_dense_mm, surface, margin_mm);
  }

  refuse_if_far(r.craniotomy);
  {
    std::ostringstream s;
    s << r.craniotomy.deactivated_dura_vertices.size() << " dura contacts off; footprint "
      << r.craniotomy.footprint_distance_mm << " mm from the surface before ICP (median "
      << r.craniotomy.footprint_elevation_mm << " mm outside), "
      << r.craniotomy.footprint_to_surface.mean_distance_all_mm << " mm after";
    watch.end("craniotomy", s.str());
  }

  IntraopTargets targets;
  targets.footprint_mm = aligned.footprint_mm;
  targets.us_vessel_points_mm = aligned.vessel_points_mm;
  targets.us_vessel_edge_normals = aligned.vessel_edge_normals;
  targets.deactivated_dura_vertices = r.craniotomy.deactivated_dura_vertices;
  if (initial_positions_mm.rows() != 0) targets.initial_positions_mm = r.prealignment.apply(initial_positions_mm);
  SolveResult solved = engine.solve(targets, parameters);
  r.solve = solved.report;
  if (solved.report.status == SolveStatus::kDiverged && targets.footprint_mm.rows() > 0) {
    // Measured on the colin27 phantom: the probe rows (beta) indent a gyral surface until
    // elements invert and the steps diverge, while the same solve without them converges.
    // Retry with the vessel and dura rows only (the craniotomy stays open), and say so.
    const std::string first = solved.report.message;
    IntraopTargets without_probe = targets;
    without_probe.footprint_mm.resize(0, 3);
    SolveResult retry = engine.solve(without_probe, parameters);
    if (retry.report.status != SolveStatus::kDiverged) {
      r.dropped_probe_rows = true;
      r.warnings.push_back("the solve with the probe contacts diverged (" + first +
                           "); the result is the solve without them (vessels and dura only)");
      solved = std::move(retry);
      r.solve = solved.report;
    }
  }
  const RigidTransform to_intraop = r.prealignment.inverse();
  r.node_positions_mm = to_intraop.apply(solved.node_positions_mm);
  r.collision_positions_mm = to_intraop.apply(solved.collision_positions_mm);
  {
    std::ostringstream s;
    s << to_string(r.solve.status) << " in " << r.solve.steps << " steps; Phi rows "
      << r.solve.by_kind[static_cast<int>(ConstraintKind::kVessel)].rows << " (" << r.solve.vessel_filter.rejected_distance
      << " outliers, " << r.solve.vessel_filter.rejected_same_segment << " duplicates rejected, "
      << r.solve.vessel_filter.edge_one_sided << " one-sided across the sweep's edge, "
      << r.solve.by_kind[static_cast<int>(ConstraintKind::kVessel)].at_force_bound << " at f_max), beta rows "
      << r.solve.by_kind[static_cast<int>(ConstraintKind::kProbe)].rows << " on boundary nodes under the probe ("
      << r.solve.probe_filter.rejected_rough << " on a rough face, " << r.solve.probe_filter.rejected_outliers
      << " outliers, "
      << r.solve.by_kind[static_cast<int>(ConstraintKind::kProbe)].at_force_bound << " at f_beta); residual "
      << r.solve.residual_mm << " mm, violation " << r.solve.violation_mm << " mm, " << r.solve.inverted_elements
      << " inverted elements";
    watch.end("solve", s.str());
  }

  if (r.solve.status == SolveStatus::kDiverged) {
    // A rigid fit of the same data is no safe fallback: where the solve fails, the data
    // (few or mismatched vessels) usually mislead ICP too. The preop model is returned
    // unchanged, so a failed registration never leaves the images worse than they were.
    r.warnings.push_back("the biomechanical solve diverged (" + r.solve.message +
                         "): the preop model is returned unchanged (no correction)");
    r.rigid = RigidTransform{};
    r.fell_back_to_preop = true;
    move_rigidly(engine, r.rigid, r);
    watch.end("fallback", r.warnings.back());
  } else if (!r.solve.converged()) {
    r.warnings.push_back("the solve did not converge (" + to_string(r.solve.status) + "): " + r.solve.message);
  }
  if (r.solve.inverted_elements > 0 && !r.fell_back_to_preop) {
    r.warnings.push_back(std::to_string(r.solve.inverted_elements) + " elements inverted in the deformed mesh");
  }
  return r;
}

}  // namespace brainshift
