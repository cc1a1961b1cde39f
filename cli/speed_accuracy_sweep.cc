#include "cli/speed_accuracy_sweep.h"

#include "cli/case_scoring.h"

#include "cli/build_model_command.h"
#include "cli/phantom_command.h"
#include "cli/register_command.h"
#include "imaging/image_io.h"
#include "intraop/elastix_reference.h"
#include "intraop/ground_truth.h"
#include "preop/case_manifest.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace brainshift::cli {
namespace {

namespace fs = std::filesystem;

// One point of the chart: a set of parameter overrides. Overrides of model.* need their
// own model bundle per case (built once, then cached under OUT/bundles).
struct Configuration {
  std::string name;
  std::vector<std::string> overrides;  // section.key=value
  std::string what;                    // legend text
};

// The default first, then one factor at a time, then coarse combinations.
const std::vector<Configuration>& configurations() {
  static const std::vector<Configuration> list = {
      {"default", {}, "the defaults of config/brainshift.yaml"},
      {"steps-1", {"solver.max_steps=1"}, "one linear step"},
      {"steps-8", {"solver.max_steps=8"}, "at most 8 steps"},
      {"steps-20", {"solver.max_steps=20"}, "at most 20 steps"},
      {"tolerance-0.01", {"solver.step_tolerance_mm=0.01"}, "step tolerance 0.01 mm"},
      {"footprint-10", {"constraints.footprint_decimation_mm=10"}, "footprint 1 point / 10 mm (paper)"},
      {"footprint-5", {"constraints.footprint_decimation_mm=5"}, "footprint 1 point / 5 mm (the default before issue 14)"},
      {"vessels-5", {"constraints.vessel_decimation_mm=5"}, "US vessels 1 point / 5 mm"},
      {"surface-6", {"model.surface_spacing_mm=6"}, "collision surface 6 mm"},
      {"mesh-15", {"model.cell_size_mm=15"}, "tets 15 mm (coarser than the default)"},
      {"mesh-12", {"model.cell_size_mm=12"}, "tets 12 mm (coarser than the default)"},
      {"mesh-7", {"model.cell_size_mm=7", "model.tumor_cell_size_mm=4"}, "tets 7 mm (tumor 4 mm)"},
      {"mesh-5-steps-20",
       {"model.cell_size_mm=5", "model.tumor_cell_size_mm=3", "model.surface_spacing_mm=6", "solver.max_steps=20"},
       "tets 5 mm (tumor 3), surface 6 mm, 20 steps"},
  };
  return list;
}

bool changes_model(const Configuration& c) {
  for (const std::string& o : c.overrides)
    if (o.rfind("model.", 0) == 0) return true;
  return false;
}

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> v;
  std::stringstream s(text);
  std::string item;
  while (std::getline(s, item, ','))
    if (!item.empty()) v.push_back(item);
  return v;
}

struct Run {
  double intraop_seconds = 0;
  double vessel_mm = 0, tumor_mm = 0, vessel_before_mm = 0, tumor_before_mm = 0;
  std::string status;  // the solve's status, or the method's name
};

Run score(const CaseManifest& manifest, const VectorVolume& field, double seconds, const std::string& status) {
  const FieldScore s = score_field(read_landmarks_json(manifest.path("landmarks")), field);
  return {seconds, s.vessel.after.mean_mm, s.tumor.after.mean_mm, s.vessel.before.mean_mm, s.tumor.before.mean_mm,
          status};
}

// `brainshift register` on one case with a configuration; the time is the product's
// intraop time from provenance.json.
Run run_configuration(const CaseManifest& manifest, const fs::path& bundle, const fs::path& out,
                      const std::vector<std::string>& overrides, const std::vector<std::string>& pass,
                      const std::string& method) {
  std::vector<std::string> reg = {"--case", manifest.folder, "--bundle", bundle.string(), "--out", out.string(),
                                  "--method", method, "--accept-unconverged"};
  reg.insert(reg.end(), pass.begin(), pass.end());
  for (const std::string& o : overrides) reg.insert(reg.end(), {"--set", o});
  run_register(Arguments(reg));
  const RegistrationOutput output = read_registration_output(out);
  const std::string status = method == "rigid" ? "rigid" : output.provenance["registration"].value("status", "?");
  return score(manifest, output.field_mm, output.provenance["intraop_seconds"].get<double>(), status);
}

}  // namespace

int run_speed_accuracy_sweep(const Arguments& args) {
  args.check_known({"case", "phantom", "seeds", "site", "out", "configs", "no-elastix", "config", "set"});
  if (!args.has("out")) throw std::invalid_argument("sweep speed-accuracy needs --out DIR");
  if (!args.has("case") && !args.has("phantom"))
    throw std::invalid_argument("sweep speed-accuracy needs --case DIR (repeatable) or --phantom KIND --seeds S,...");
  const fs::path out(args.get("out", ""));
  fs::create_directories(out);
  std::vector<std::string> pass;
  if (args.has("config")) pass.insert(pass.end(), {"--config", args.get("config", "")});
  for (const std::string& s : args.all("set")) pass.insert(pass.end(), {"--set", s});

  // The cases: given folders, or phantoms generated (once) under OUT/cases.
  std::vector<std::string> cases = args.all("case");
  if (args.has("phantom")) {
    for (const std::string& seed : split(args.get("seeds", "1"))) {
      const std::string kind = args.get("phantom", "");
      const fs::path dir = out / "cases" / (kind + "-s" + seed);
      if (!fs::exists(dir / "case.json")) {
        std::vector<std::string> phantom = {kind, "--seed", seed, "--out", dir.string()};
        if (args.has("site")) phantom.insert(phantom.end(), {"--site", args.get("site", "")});
        run_phantom(Arguments(phantom));
      }
      cases.push_back(dir.string());
    }
  }
  std::vector<Configuration> chosen;
  if (args.has("configs")) {
    for (const std::string& name : split(args.get("configs", ""))) {
      auto it = std::find_if(configurations().begin(), configurations().end(),
                             [&](const Configuration& c) { return c.name == name; });
      if (it == configurations().end()) {
        std::string known;
        for (const Configuration& c : configurations()) known += " " + c.name;
        throw std::invalid_argument("unknown configuration '" + name + "' (known:" + known + ")");
      }
      chosen.push_back(*it);
    }
  } else {
    chosen = configurations();
  }

  std::ofstream runs_csv(out / "speed_accuracy_runs.csv");
  runs_csv << "configuration,case,status,intraop_seconds,vessel_mm,tumor_mm,vessel_before_mm,tumor_before_mm\n";
  std::ofstream csv(out / "speed_accuracy.csv");
  csv << "configuration,description,is_default,is_reference,intraop_seconds,vessel_mm,tumor_mm,vessel_before_mm,"
         "tumor_before_mm,cases\n";
  auto record = [&](const std::string& name, const std::string& what, bool is_default, bool reference,
                    const std::vector<Run>& runs) {
    Run mean;
    for (const Run& r : runs) {
      mean.intraop_seconds += r.intraop_seconds / runs.size();
      mean.vessel_mm += r.vessel_mm / runs.size();
      mean.tumor_mm += r.tumor_mm / runs.size();
      mean.vessel_before_mm += r.vessel_before_mm / runs.size();
      mean.tumor_before_mm += r.tumor_before_mm / runs.size();
    }
    csv << name << ",\"" << what << "\"," << is_default << "," << reference << "," << mean.intraop_seconds << ","
        << mean.vessel_mm << "," << mean.tumor_mm << "," << mean.vessel_before_mm << "," << mean.tumor_before_mm << ","
        << runs.size() << "\n";
    csv.flush();
    spdlog::info("{:<15} {:6.2f} s  vessel {:.2f} mm ({:.0f}% corrected)  tumor {:.2f} mm ({:.0f}% corrected)", name,
                 mean.intraop_seconds, mean.vessel_mm, 100 * (1 - mean.vessel_mm / mean.vessel_before_mm),
                 mean.tumor_mm, 100 * (1 - mean.tumor_mm / mean.tumor_before_mm));
  };
  auto log_run = [&](const std::string& name, const CaseManifest& manifest, const Run& r) {
    runs_csv << name << "," << manifest.folder_name << "," << r.status << "," << r.intraop_seconds
             << "," << r.vessel_mm << "," << r.tumor_mm << "," << r.vessel_before_mm << "," << r.tumor_before_mm
             << "\n";
    runs_csv.flush();
  };

  for (const Configuration& c : chosen) {
    std::vector<Run> runs;
    for (const std::string& case_dir : cases) {
      const CaseManifest manifest = read_case_manifest(case_dir);
      // Every configuration gets a bundle built with its model parameters (cached); the
      // case's own model.bsm may come from other settings.
      const fs::path bundle =
          out / "bundles" / (manifest.folder_name + "-" + (changes_model(c) ? c.name : "default") + ".bsm");
      if (!fs::exists(bundle)) {
        fs::create_directories(bundle.parent_path());
        std::vector<std::string> build = {"--case", case_dir, "--out", bundle.string()};
        build.insert(build.end(), pass.begin(), pass.end());
        for (const std::string& o : c.overrides)
          if (o.rfind("model.", 0) == 0) build.insert(build.end(), {"--set", o});
        run_build_model(Arguments(build));
      }
      std::vector<std::string> overrides;
      for (const std::string& o : c.overrides)
        if (o.rfind("model.", 0) != 0) overrides.push_back(o);
      const fs::path run_dir = out / "runs" / c.name / manifest.folder_name;
      runs.push_back(run_configuration(manifest, bundle, run_dir, overrides, pass, "biomechanical"));
      log_run(c.name, manifest, runs.back());
      fs::remove_all(run_dir);  // the figures are in the CSVs; the volumes would fill the disk
    }
    record(c.name, c.what, c.name == "default", false, runs);
  }

  // Reference points on the same cases.
  std::vector<Run> rigid, elastix;
  for (const std::string& case_dir : cases) {
    const CaseManifest manifest = read_case_manifest(case_dir);
    const fs::path run_dir = out / "runs" / "rigid" / manifest.folder_name;
    rigid.push_back(run_configuration(
        manifest, out / "bundles" / (manifest.folder_name + "-default.bsm"), run_dir, {}, pass, "rigid"));
    log_run("rigid", manifest, rigid.back());
    fs::remove_all(run_dir);
    if (!args.has("no-elastix")) {
      const ElastixResult e =
          run_elastix_reference(read_scalar_volume(manifest.path("mri")), read_scalar_volume(manifest.path("bmode")));
      elastix.push_back(score(manifest, e.forward_displacement_mm, e.seconds, "elastix"));
      log_run("elastix", manifest, elastix.back());
    }
  }
  record("rigid", "rigid vessel ICP (Reinertsen 2014)", false, true, rigid);
  if (!elastix.empty()) record("elastix", "elastix rigid + B-spline MI, MRI to B-mode", false, true, elastix);
  csv.close();
  runs_csv.close();

  const std::string script = std::string(BRAINSHIFT_SOURCE_DIR) + "/scripts/plot_speed_accuracy.py";
  const std::string command = "/usr/bin/python3 '" + script + "' '" + (out / "speed_accuracy.csv").string() + "' '" +
                              (out / "speed_accuracy.png").string() + "'";
  if (std::system(command.c_str()) != 0) spdlog::warn("no chart drawn ({} failed); the CSV is written", command);
  spdlog::info("speed-accuracy chart: {} and {}", (out / "speed_accuracy.csv").string(),
               (out / "speed_accuracy.png").string());
  return 0;
}

}  // namespace brainshift::cli
