#include "cli/sweep_command.h"

#include "cli/build_model_command.h"
#include "cli/localization_sweep.h"
#include "cli/phantom_command.h"
#include "cli/speed_accuracy_sweep.h"
#include "core/registration_engine.h"
#include "imaging/image_io.h"
#include "intraop/ground_truth.h"
#include "intraop/image_update.h"
#include "intraop/intraop_registration.h"
#include "intraop/us_extraction.h"
#include "preop/case_manifest.h"
#include "preop/model_bundle.h"
#include "preop/phantom/skeleton_noise.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>

namespace brainshift::cli {

const char* const kSweepHelp = R"(brainshift sweep - the robustness grid (paper Fig. 12), the speed-accuracy chart, localization errors

Usage:
  brainshift sweep robustness (--phantom colin27|ellipsoid | --case DIR) --seed S --out DIR
                              [--grid truth] [--removed 0,25,50,75,96] [--added 0,25,50,100] [--draws 3]
                              | --grid extraction [--threshold-factors 0.5,0.75,1,1.5,2]
  brainshift sweep speed-accuracy (--case DIR ... | --phantom KIND --seeds 1,2,3 [--site SITE])
                              --out DIR [--configs NAME,...] [--no-elastix]
  brainshift sweep localization --case DIR ... --out DIR [--offsets-mm 0,6,9]

speed-accuracy registers every case with each configuration (default; steps-1, steps-8,
steps-20: solver.max_steps; tolerance-0.01: solver.step_tolerance_mm; footprint-10, footprint-5,
vessels-5: decimation steps; surface-6, mesh-15, mesh-12, mesh-7, mesh-5-steps-20: other tet sizes or
collision surfaces) through `brainshift register`, each with a model bundle built with its
own model parameters (cached in DIR/bundles), and the rigid baseline and elastix (unless
--no-elastix) on the same cases. Writes DIR/speed_accuracy_runs.csv (one row per
configuration and case: intraop seconds from provenance.json, mean vessel and tumor
landmark errors), DIR/speed_accuracy.csv (means over the cases) and
DIR/speed_accuracy.png (intraop time against tumor and vessel error, Pareto fronts and default
marked; scripts/plot_speed_accuracy.py).

robustness:

Generates the phantom case (DIR/case, once; or uses the phantom folder --case) and its
model bundle (once, when the case has no model.bsm), then registers grids of degraded US
vessel data with our method and the rigid baseline and scores both fields on the
landmarks. The probe footprint always comes from the product's B-mode extraction.
  --grid truth (default): the paper's Fig. 12 (§7.2.2). The US vessels are the phantom's
    TRUE deformed vessel tree inside the US sweep, not an extraction, degraded by the noise
    model: +-0.5 mm perturbation, PCT % of the nodes removed with their 1st-5th level
    neighbours, PCT % added as spurious vessels; `--draws` seeds a cell, and each cell holds
    the median over its draws of the mean vessel and tumor landmark errors. Writes
    DIR/robustness.csv.
  --grid extraction: the product's own Doppler extraction, its threshold set to the
    automatic value times each of --threshold-factors (default 0.5,0.75,1,1.5,2: -50% to
    +100%, as an operator would turn it). Writes DIR/robustness_extraction.csv.
A draw fails when a method refuses its data (too few vessel points, say) or its solve
diverges: it counts as no correction (the preop error) and in the failed_draws column. A
draw whose biomechanical solve did not converge (max_steps, stopped) is scored as it is and
counted in unconverged_draws. Columns: grid, removed_percent, added_percent (truth grid) or
threshold_factor, doppler_threshold (extraction grid), method, vessel_mm, tumor_mm,
vessel_before_mm, tumor_before_mm, draws, failed_draws, unconverged_draws, vessel_view_mm,
vessel_view_before_mm (the true tree's nodes in the US view, scored as `evaluate` scores
them; empty when the case's tree has no points_before). DIR/robustness.png
or DIR/robustness_extraction.png is drawn by scripts/plot_robustness.py (/usr/bin/python3
and matplotlib, when present): failed draws are marked in their cells.

localization:

What a localization error does (the paper's patient 3). For each offset, each case's
Doppler and B-mode volumes are moved rigidly by that many mm along the outward normal of
its craniotomy (the case's craniotomy role, as a phantom writes it; negative: inwards) and
registered three ways: ours (the defaults: pre-aligned when the footprint lies outside the
brain surface), ours-follow (intraop.rigid_prealign=0) and rigid. The case's model.bsm is
used, or one is built into DIR/bundles. Each field is scored on the landmarks twice, since
the data cannot say which error it is: against the case's truth (a probe calibration
error: the US alone is wrong) and against the truth moved by the offset (a patient
registration error: the tracked tools share it, so following the US is right; columns
*_e_mm). Writes DIR/localization_runs.csv (offset, case, method, status, the footprint's
elevation over the brain surface, whether it was flagged and pre-aligned, the errors) and
DIR/localization.csv (means per offset and method, worst vessel case, cases flagged).
)";

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// The draws of one cell for one method: their landmark errors and how many failed or did
// not converge (the help text).
struct CellDraws {
  std::vector<double> vessel_mm, tumor_mm, vessel_view_mm;
  int failed = 0, unconverged = 0;
};

// What a grid shares: the case, its engine and truth, and the US view (its B-mode).
struct GridScene {
  const ModelBundle& bundle;
  const RegistrationEngine& engine;
  const CaseTruth& truth;
  const VoxelGrid& mri_grid;
  const ScalarVolume& us_view;
  double vessel_before_mm = 0, tumor_before_mm = 0;
  std::optional<double> vessel_view_before_mm;  // nullopt: no tree-in-view score on this case
};

constexpr RegistrationMethod kGridMethods[] = {RegistrationMethod::kBiomechanical, RegistrationMethod::kRigid};

// A failed draw: no correction, the preop error.
void add_failed_draw(const GridScene& scene, CellDraws& draws) {
  ++draws.failed;
  draws.vessel_mm.push_back(scene.vessel_before_mm);
  draws.tumor_mm.push_back(scene.tumor_before_mm);
  if (scene.vessel_view_before_mm) draws.vessel_view_mm.push_back(*scene.vessel_view_before_mm);
}

// Registers one draw's data with `method` and adds its scores to `draws`.
void register_draw(const GridScene& scene, const UsData& data, const Parameters& parameters, RegistrationMethod method,
                   const std::string& cell, CellDraws& draws) {
  try {
    const IntraopResult result = register_intraop(scene.engine, data, parameters, method);
    if (!result.fell_back_to_preop) {
      if (method == RegistrationMethod::kBiomechanical && !result.solve.converged()) ++draws.unconverged;
      const VectorVolume field =
          forward_displacement_field(scene.bundle.model.mesh, result.node_positions_mm, scene.mri_grid).displacement_mm;
      const FieldScore score = score_field(scene.truth, field);
      draws.vessel_mm.push_back(score.vessel.after.mean_mm);
      draws.tumor_mm.push_back(score.tumor.after.mean_mm);
      if (const auto view = score_tree_in_view(scene.truth, scene.us_view, field)) {
        draws.vessel_view_mm.push_back(view->after.mean_mm);
      }
      return;
    }
    spdlog::warn("{} {}: the solve diverged, no correction", cell, to_string(method));
  } catch (const std::invalid_argument& e) {
    spdlog::warn("{} {}: {}", cell, to_string(method), e.what());
  }
  add_failed_draw(scene, draws);
}

// One CSV row per method of a cell (`prefix`: the grid's own columns), and its log line.
void write_cell(std::ofstream& csv, const std::string& prefix, const std::string& cell, const GridScene& scene,
                const std::map<RegistrationMethod, CellDraws>& cells) {
  for (RegistrationMethod method : kGridMethods) {
    const CellDraws& d = cells.at(method);
    csv << prefix << "," << to_string(method) << "," << median(d.vessel_mm) << "," << median(d.tumor_mm) << ","
        << scene.vessel_before_mm << "," << scene.tumor_before_mm << "," << d.vessel_mm.size() << "," << d.failed << ","
        << d.unconverged << ",";
    if (scene.vessel_view_before_mm) {
      csv << median(d.vessel_view_mm) << "," << *scene.vessel_view_before_mm;
    } else {
      csv << ",";
    }
    csv << "\n";
    spdlog::info("{}  {:<13} vessel {:.2f} mm  tumor {:.2f} mm  (before {:.2f} / {:.2f}); {} of {} draws failed, {} unconverged",
                 cell, to_string(method), median(d.vessel_mm), median(d.tumor_mm), scene.vessel_before_mm,
                 scene.tumor_before_mm, d.failed, d.vessel_mm.size(), d.unconverged);
  }
}

void draw_chart(const std::filesystem::path& csv_file, const std::filesystem::path& png_file) {
  const std::string script = std::string(BRAINSHIFT_SOURCE_DIR) + "/scripts/plot_robustness.py";
  const std::string command = "/usr/bin/python3 '" + script + "' '" + csv_file.string() + "' '" + png_file.string() + "'";
  if (std::system(command.c_str()) != 0) spdlog::warn("no chart drawn ({} failed); the CSV is written", command);
  spdlog::info("robustness grid: {} and {}", csv_file.string(), png_file.string());
}

}  // namespace

int run_sweep(const Arguments& args) {
  if (args.positional().size() == 1 && args.positional()[0] == "speed-accuracy") return run_speed_accuracy_sweep(args);
  if (args.positional().size() == 1 && args.positional()[0] == "localization") return run_localization_sweep(args);
  args.check_known({"phantom", "case", "seed", "out", "grid", "removed", "added", "draws", "threshold-factors", "config", "set"});
  if (args.positional().size() != 1 || args.positional()[0] != "robustness")
    throw std::invalid_argument("sweep needs one kind: robustness, speed-accuracy or localization");
  if ((!args.has("phantom") && !args.has("case")) || !args.has("out"))
    throw std::invalid_argument("sweep robustness needs --phantom KIND (or --case DIR) and --out DIR");
  const std::string seed = args.get("seed", "1");
  const std::filesystem::path out(args.get("out", ""));
  std::filesystem::create_directories(out);
  const std::filesystem::path case_dir = args.has("case") ? std::filesystem::path(args.get("case", "")) : out / "case";
  const std::string grid = args.get("grid", "truth");
  if (grid != "truth" && grid != "extraction")
    throw std::invalid_argument("--grid must be truth or extraction, not '" + grid + "'");
  const std::vector<double> removed = args.get_doubles("removed", "0,25,50,75,96");
  const std::vector<double> added = args.get_doubles("added", "0,25,50,100");
  const std::vector<double> factors = args.get_doubles("threshold-factors", "0.5,0.75,1,1.5,2");
  for (double f : factors) {
    if (!(f > 0)) throw std::invalid_argument("--threshold-factors must be > 0, not " + std::to_string(f));
  }
  const int draws = args.get_int("draws", 3);
  if (draws < 1) throw std::invalid_argument("--draws must be >= 1");
  std::vector<std::string> pass;
  if (args.has("config")) pass.insert(pass.end(), {"--config", args.get("config", "")});
  for (const std::string& s : args.all("set")) pass.insert(pass.end(), {"--set", s});

  if (!std::filesystem::exists(case_dir / "case.json") && args.has("phantom"))
    run_phantom(Arguments({args.get("phantom", ""), "--seed", seed, "--out", case_dir.string()}));
  if (!std::filesystem::exists(case_dir / "model.bsm")) {
    std::vector<std::string> build = {"--case", case_dir.string()};
    build.insert(build.end(), pass.begin(), pass.end());
    run_build_model(Arguments(build));
  }
  const Parameters defaults = load_parameters(Arguments(pass));
  const CaseManifest manifest = read_case_manifest(case_dir.string());
  const ModelBundle bundle = load_model_bundle((case_dir / "model.bsm").string());
  Parameters parameters = defaults;
  parameters.labels = bundle.parameters.labels;
  parameters.model = bundle.parameters.model;
  parameters.material = bundle.parameters.material;
  const RegistrationEngine engine(bundle.model, bundle.compliance);
  CaseTruth truth = read_landmarks_json(manifest.path("landmarks"));
  read_vessel_tree_json(manifest.path("vessel_tree"), &truth);
  const ScalarVolume bmode = read_scalar_volume(manifest.path("bmode"));
  const VoxelGrid mri_grid(bundle.mri);
  GridScene scene{bundle, engine, truth, mri_grid, bmode, 0, 0, std::nullopt};
  {
    const VectorVolume zero = make_volume<std::array<float, 3>>(bundle.mri.size, bundle.mri.X_ras_ijk, {0, 0, 0});
    const FieldScore preop = score_field(truth, zero);
    scene.vessel_before_mm = preop.vessel.before.mean_mm;
    scene.tumor_before_mm = preop.tumor.before.mean_mm;
    if (const auto view = score_tree_in_view(truth, bmode, zero)) scene.vessel_view_before_mm = view->before.mean_mm;
  }
  const std::string header = "method,vessel_mm,tumor_mm,vessel_before_mm,tumor_before_mm,draws,failed_draws,"
                             "unconverged_draws,vessel_view_mm,vessel_view_before_mm\n";

  if (grid == "extraction") {
    const ScalarVolume doppler = read_scalar_volume(manifest.path("doppler"));
    Parameters automatic = parameters;
    automatic.intraop.doppler_threshold = 0;
    const double auto_threshold = extract_us_data(doppler, bmode, automatic).doppler_threshold;
    spdlog::info("automatic Doppler threshold {:.1f}", auto_threshold);
    const std::filesystem::path csv_file = out / "robustness_extraction.csv";
    std::ofstream csv(csv_file);
    csv << "grid,threshold_factor,doppler_threshold," << header;
    for (double f : factors) {
      Parameters p = parameters;
      p.intraop.doppler_threshold = f * auto_threshold;
      const std::string cell = "threshold x" + std::to_string(f).substr(0, 4);
      std::map<RegistrationMethod, CellDraws> cells;
      std::optional<UsExtraction> x;
      try {
        x = extract_us_data(doppler, bmode, p);
      } catch (const std::exception& e) {
        spdlog::warn("{}: the extraction failed: {}", cell, e.what());
      }
      for (RegistrationMethod method : kGridMethods) {
        if (x) {
          register_draw(scene, x->data, p, method, cell, cells[method]);
        } else {
          add_failed_draw(scene, cells[method]);
        }
      }
      write_cell(csv, "extraction," + std::to_string(f) + "," + std::to_string(p.intraop.doppler_threshold), cell, scene,
                 cells);
    }
    csv.close();
    draw_chart(csv_file, out / "robustness_extraction.png");
    return 0;
  }

  const SkeletonGraph seen = tree_inside_volume(truth.vessel_tree_after, bmode);
  const std::filesystem::path csv_file = out / "robustness.csv";
  std::ofstream csv(csv_file);
  csv << "grid,removed_percent,added_percent," << header;
  for (double r : removed) {
    for (double a : added) {
      std::map<RegistrationMethod, CellDraws> cells;
      const std::string cell = "removed " + std::to_string(static_cast<int>(r)) + "% added " +
                               std::to_string(static_cast<int>(a)) + "%";
      for (int d = 0; d < draws; ++d) {
        SkeletonNoiseOptions noise;
        noise.removed_percent = r;
        noise.added_percent = a;
        const SkeletonGraph noisy = add_skeleton_noise(seen, noise, std::stoull(seed) * 1000 + static_cast<std::uint64_t>(d));
        const UsExtraction x = extract_us_data(noisy, bmode, parameters);
        for (RegistrationMethod method : kGridMethods) {
          register_draw(scene, x.data, parameters, method, cell + " draw " + std::to_string(d), cells[method]);
        }
      }
      std::ostringstream prefix;
      prefix << "truth_skeleton," << r << "," << a;
      write_cell(csv, prefix.str(), cell, scene, cells);
    }
  }
  csv.close();
  draw_chart(csv_file, out / "robustness.png");
  return 0;
}

}  // namespace brainshift::cli
