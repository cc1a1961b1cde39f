#include "cli/bench_engine.h"

#include "core/registration_engine.h"
#include "core/synthetic_scene.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace brainshift::cli {

const char* const kBenchEngineHelp = R"(brainshift bench engine - time the engine on procedural hemisphere meshes

For each target node count, builds a hemi-ellipsoid brain (70 x 85 x 60 mm) with a
stiffer tumor, a smooth collision surface (Psi on every vertex but the craniotomy, Omega
on the midline), a vessel tree and a sag of --sag mm at a craniotomy, then measures:
assembly of K0, its CHOLMOD factorization, the barycentric mapping, the compliance
precomputation C = J K0^-1 J^T, one registration solve, and the peak resident memory
of that size. Prints a table, the growth exponent of each time with the node count
(least-squares slope of log time against log nodes), and writes JSON with --out.

Options:
  --sizes N,N,...         target node counts (default 1000,5000,20000,50000)
  --surface-spacing MM    the collision surface is the boundary of a mesh of this
                          spacing when coarser than the FE mesh (the paper decimates
                          the FE surface), else the FE boundary (default 6: on the
                          10k-node brain, 4 mm gave the same vessel error 5x slower)
  --sag MM                shift at the craniotomy centre (default 6)
  --seed S                seed of the US vessel noise (default 1)
  --out FILE              write the figures as JSON
  --config FILE           parameter file (default config/brainshift.yaml)
  --set KEY=VALUE         override one parameter (repeatable)
)";

namespace {

// Spacing that gives about `nodes` grid nodes in the 7.48e5 mm^3 hemi-ellipsoid (the
// boundary layer adds about 40% to volume / spacing^3 at these sizes).
double spacing_for_nodes(double nodes) { return std::cbrt(1.4 * 2.0 / 3.0 * M_PI * 70 * 85 * 60 / nodes); }

// Peak resident set (VmHWM) in MiB, and its reset (Linux clear_refs "5").
double peak_memory_mib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return -1;
}

void reset_peak_memory() {
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
}

double mean_vessel_error_mm(const Positions& a, const Positions& b, const Eigen::Vector3d& c, double radius) {
  double sum = 0;
  int n = 0;
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    if ((b.row(i).transpose() - c).norm() > radius) continue;
    sum += (a.row(i) - b.row(i)).norm();
    ++n;
  }
  return n ? sum / n : 0;
}

double slope_log_log(const std::vector<double>& x, const std::vector<double>& y) {
  const std::size_t n = x.size();
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double lx = std::log(x[i]), ly = std::log(std::max(y[i], 1e-9));
    sx += lx, sy += ly, sxx += lx * lx, sxy += lx * ly;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

std::vector<int> parse_sizes(const std::string& text) {
  std::vector<int> sizes;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) {
    std::size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != item.size() || v < 100) throw std::invalid_argument("--sizes: '" + item + "' is not a node count >= 100");
    sizes.push_back(v);
  }
  return sizes;
}

}  // namespace

int run_bench_engine(const Arguments& args) {
  args.check_known({"sizes", "surface-spacing", "sag", "seed", "out", "config", "set", "help"});
  const Parameters parameters = load_parameters(args);
  const std::vector<int> sizes = parse_sizes(args.get("sizes", "1000,5000,20000,50000"));
  const double surface_spacing = args.get_double("surface-spacing", 6.0);
  if (!(surface_spacing > 0)) throw std::invalid_argument("--surface-spacing must be > 0 mm");
  const double sag_mm = args.get_double("sag", 6.0);
  const int seed = args.get_int("seed", 1);
  if (seed < 0) throw std::invalid_argument("--seed must be >= 0");

  nlohmann::json out = nlohmann::json::array();
  std::vector<double> nodes, t_assembly, t_factor, t_compliance, t_solve, memory;
  std::printf("%8s %8s %7s %6s %6s %9s %9s %9s %9s %9s %5s %6s %9s %9s %9s\n", "nodes", "tets", "h_mm", "surf",
              "rows", "assemb_s", "factor_s", "mapping_s", "complia_s", "solve_s", "steps", "as_it", "peak_MiB",
              "err0_mm", "err_mm");
  for (int target : sizes) {
    reset_peak_memory();
    SyntheticSceneOptions o;
    o.fe_spacing_mm = spacing_for_nodes(target);
    o.surface_spacing_mm = surface_spacing;
    o.sag_mm = sag_mm;
    o.seed = static_cast<std::uint32_t>(seed);
    o.vessel_sampling_mm = parameters.constraints.vessel_decimation_mm;
    o.footprint_sampling_mm = parameters.constraints.footprint_decimation_mm;
    const SyntheticScene scene = make_synthetic_scene(o, parameters.material);
    spdlog::info("size {}: {} nodes, {} tets, {} surface vertices, {} vessel points", target,
                 scene.model.mesh.node_count(), scene.model.mesh.tet_count(), scene.model.surface.vertices_mm.rows(),
                 scene.model.vessels.points_mm.rows());
    const RegistrationEngine engine(scene.model);
    const SolveResult result = engine.solve(scene.targets, parameters);
    const PrecomputeTimings& pt = engine.precompute_timings();
    const SolveReport& r = result.report;
    int rows = 0;
    for (const auto& k : r.by_kind) rows += k.rows;
    const int offset = engine.vessel_vertex_offset();
    const Positions vessels_after = result.collision_positions_mm.bottomRows(result.collision_positions_mm.rows() - offset);
    const double err0 = mean_vessel_error_mm(scene.model.vessels.points_mm, scene.true_vessel_positions_mm,
                                             scene.craniotomy_centre_mm, 40);
    const double err = mean_vessel_error_mm(vessels_after, scene.true_vessel_positions_mm, scene.craniotomy_centre_mm, 40);
    const double peak = peak_memory_mib();
    std::printf("%8d %8d %7.2f %6ld %6d %9.3f %9.3f %9.3f %9.3f %9.3f %5d %6d %9.0f %9.2f %9.2f\n",
                scene.model.mesh.node_count(), scene.model.mesh.tet_count(), o.fe_spacing_mm,
                static_cast<long>(scene.model.surface.vertices_mm.rows()), rows, pt.assembly_s, pt.factorization_s,
                pt.mapping_s, pt.compliance_s, r.timings.total_s, r.steps, r.active_set_iterations, peak, err0, err);
    std::fflush(stdout);
    nodes.push_back(scene.model.mesh.node_count());
    t_assembly.push_back(pt.assembly_s);
    t_factor.push_back(pt.factorization_s);
    t_compliance.push_back(pt.compliance_s);
    t_solve.push_back(r.timings.total_s);
    memory.push_back(peak);
    nlohmann::json rec = {
        {"nodes", scene.model.mesh.node_count()},
        {"tets", scene.model.mesh.tet_count()},
        {"fe_spacing_mm", o.fe_spacing_mm},
        {"surface_vertices", scene.model.surface.vertices_mm.rows()},
        {"vessel_points", scene.model.vessels.points_mm.rows()},
        {"collision_vertices", engine.collision_vertex_count()},
        {"assembly_s", pt.assembly_s},
        {"factorization_s", pt.factorization_s},
        {"mapping_s", pt.mapping_s},
        {"compliance_s", pt.compliance_s},
        {"dura_surface_s", pt.dura_surface_s},
        {"solve_s", r.timings.total_s},
        {"solve_phases_s",
         {{"forces", r.timings.forces_s}, {"free_motion", r.timings.free_motion_s}, {"detection", r.timings.detection_s},
          {"compliance", r.timings.compliance_s}, {"constraint_solve", r.timings.constraint_solve_s}, {"corrective", r.timings.corrective_s}}},
        {"status", to_string(r.status)},
        {"steps", r.steps},
        {"active_set_iterations", r.active_set_iterations},
        {"factorizations", r.factorizations},
        {"pgs_fallbacks", r.pgs_fallbacks},
        {"w_columns_built", r.w_columns_built},
        {"rows", rows},
        {"peak_memory_mib", peak},
        {"vessel_error_before_mm", err0},
        {"vessel_error_after_mm", err},
    };
    for (int k = 0; k < kConstraintKindCount; ++k) {
      const auto& s = r.by_kind[k];
      rec["constraints"][to_string(static_cast<ConstraintKind>(k))] = {
          {"rows", s.rows}, {"max_violation_mm", s.max_violation_mm}, {"at_force_bound", s.at_force_bound}};
    }
    out.push_back(rec);
  }
  if (nodes.size() >= 2) {
    std::printf("growth exponent (time ~ nodes^k): assembly %.2f, factorization %.2f, compliance %.2f, solve %.2f, "
                "memory %.2f\n",
                slope_log_log(nodes, t_assembly), slope_log_log(nodes, t_factor), slope_log_log(nodes, t_compliance),
                slope_log_log(nodes, t_solve), slope_log_log(nodes, memory));
  }
  if (args.has("out")) {
    std::ofstream f(args.get("out", ""));
    if (!f) throw std::runtime_error("cannot write '" + args.get("out", "") + "'");
    f << out.dump(2) << "\n";
  }
  return 0;
}

}  // namespace brainshift::cli
