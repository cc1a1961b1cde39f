#include "cli/sweep_command.h"

#include "cli/build_model_command.h"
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
#include <sstream>

namespace brainshift::cli {

const char* const kSweepHelp = R"(brainshift sweep - the robustness grid (paper Fig. 12) and the speed-accuracy chart

Usage:
  brainshift sweep robustness (--phantom colin27|ellipsoid | --case DIR) --seed S --out DIR
                              [--removed 0,25,50,75,96] [--added 0,25,50,100] [--draws 3]
  brainshift sweep speed-accuracy (--case DIR ... | --phantom KIND --seeds 1,2,3 [--site SITE])
                              --out DIR [--configs NAME,...] [--no-elastix]

speed-accuracy registers every case with each configuration (default; steps-1, steps-8,
steps-20: solver.max_steps; pgs-500: Gauss-Seidel sweeps; footprint-10, footprint-3,
vessels-5: decimation steps; surface-6, mesh-7, mesh-5-steps-20: other tet sizes or
collision surfaces) through `brainshift register`, each with a model bundle built with its
own model parameters (cached in DIR/bundles), and the rigid baseline and elastix (unless
--no-elastix) on the same cases. Writes DIR/speed_accuracy_runs.csv (one row per
configuration and case: intraop seconds from provenance.json, mean vessel and tumor
landmark errors), DIR/speed_accuracy.csv (means over the cases) and
DIR/speed_accuracy.png (intraop time against tumor error, Pareto front and default
marked; scripts/plot_speed_accuracy.py).

robustness:

Generates the phantom case (DIR/case, once; or uses the phantom folder --case) and its
model bundle (once, when the case has no model.bsm), then for every
cell applies the §7.2.2 noise model (+-0.5 mm perturbation, PCT % of the nodes removed with
their 1st-5th level neighbours, PCT % added as spurious vessels) to the true deformed
vessel tree inside the US sweep, `--draws` times with different seeds, registers each
draw with our method and the rigid baseline, and scores both fields on the landmarks.
Each cell holds the median over the draws of the mean vessel and tumor landmark errors.
Writes DIR/robustness.csv (removed_percent, added_percent, method, vessel_mm, tumor_mm,
vessel_before_mm, tumor_before_mm) and DIR/robustness.png (heatmaps, drawn by
scripts/plot_robustness.py with /usr/bin/python3 and matplotlib, when present).
)";

namespace {

std::vector<double> list_of(const std::string& text) {
  std::vector<double> v;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ',')) v.push_back(std::stod(item));
  if (v.empty()) throw std::invalid_argument("empty list '" + text + "'");
  return v;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int run_sweep(const Arguments& args) {
  if (args.positional().size() == 1 && args.positional()[0] == "speed-accuracy") return run_speed_accuracy_sweep(args);
  args.check_known({"phantom", "case", "seed", "out", "removed", "added", "draws", "config", "set"});
  if (args.positional().size() != 1 || args.positional()[0] != "robustness")
    throw std::invalid_argument("sweep needs one kind: robustness or speed-accuracy");
  if ((!args.has("phantom") && !args.has("case")) || !args.has("out"))
    throw std::invalid_argument("sweep robustness needs --phantom KIND (or --case DIR) and --out DIR");
  const std::string seed = args.get("seed", "1");
  const std::filesystem::path out(args.get("out", ""));
  std::filesystem::create_directories(out);
  const std::filesystem::path case_dir = args.has("case") ? std::filesystem::path(args.get("case", "")) : out / "case";
  const std::vector<double> removed = list_of(args.get("removed", "0,25,50,75,96"));
  const std::vector<double> added = list_of(args.get("added", "0,25,50,100"));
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
  const SkeletonGraph seen = tree_inside_volume(truth.vessel_tree_after, bmode);
  const VoxelGrid mri_grid(bundle.mri);

  std::ofstream csv(out / "robustness.csv");
  csv << "removed_percent,added_percent,method,vessel_mm,tumor_mm,vessel_before_mm,tumor_before_mm\n";
  for (double r : removed) {
    for (double a : added) {
      std::map<RegistrationMethod, std::vector<double>> vessel, tumor;
      double vessel_before = 0, tumor_before = 0;
      for (int d = 0; d < draws; ++d) {
        SkeletonNoiseOptions noise;
        noise.removed_percent = r;
        noise.added_percent = a;
        const SkeletonGraph noisy = add_skeleton_noise(seen, noise, std::stoull(seed) * 1000 + static_cast<std::uint64_t>(d));
        const UsExtraction x = extract_us_data(noisy, bmode, parameters);
        for (RegistrationMethod method : {RegistrationMethod::kBiomechanical, RegistrationMethod::kRigid}) {
          FieldScore score;
          try {
            const IntraopResult result = register_intraop(engine, x.data, parameters, method);
            score = score_field(truth, forward_displacement_field(bundle.model.mesh, result.node_positions_mm, mri_grid)
                                           .displacement_mm);
          } catch (const std::invalid_argument& e) {
            // Too little data for the method (e.g. fewer than 3 vessel points): no correction.
            spdlog::warn("removed {}% added {}% draw {} {}: {}", r, a, d, to_string(method), e.what());
            score = score_field(truth, make_volume<std::array<float, 3>>(bundle.mri.size, bundle.mri.X_ras_ijk, {0, 0, 0}));
          }
          vessel[method].push_back(score.vessel.after.mean_mm);
          tumor[method].push_back(score.tumor.after.mean_mm);
          vessel_before = score.vessel.before.mean_mm;
          tumor_before = score.tumor.before.mean_mm;
        }
      }
      for (RegistrationMethod method : {RegistrationMethod::kBiomechanical, RegistrationMethod::kRigid}) {
        csv << r << "," << a << "," << to_string(method) << "," << median(vessel[method]) << "," << median(tumor[method])
            << "," << vessel_before << "," << tumor_before << "\n";
        spdlog::info("removed {:3.0f}% added {:3.0f}%  {:<13} vessel {:.2f} mm  tumor {:.2f} mm  (before {:.2f} / {:.2f})", r,
                     a, to_string(method), median(vessel[method]), median(tumor[method]), vessel_before, tumor_before);
      }
    }
  }
  csv.close();
  const std::string script = std::string(BRAINSHIFT_SOURCE_DIR) + "/scripts/plot_robustness.py";
  const std::string command = "/usr/bin/python3 '" + script + "' '" + (out / "robustness.csv").string() + "' '" +
                              (out / "robustness.png").string() + "'";
  if (std::system(command.c_str()) != 0) spdlog::warn("no chart drawn ({} failed); the CSV is written", command);
  spdlog::info("robustness grid: {} and {}", (out / "robustness.csv").string(), (out / "robustness.png").string());
  return 0;
}

}  // namespace brainshift::cli
