#include "cli/validate_command.h"

#include "cli/build_model_command.h"
#include "cli/case_scoring.h"
#include "cli/phantom_command.h"
#include "cli/reconstruct_command.h"
#include "cli/register_command.h"
#include "imaging/image_io.h"
#include "intraop/elastix_reference.h"
#include "intraop/ground_truth.h"
#include "intraop/us_extraction.h"
#include "intraop/voxel_grid.h"
#include "preop/model_bundle.h"
#include "preop/case_manifest.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

namespace brainshift::cli {

const char* const kValidateHelp = R"(brainshift validate - the validation suite: our method, rigid and elastix on phantom cases

Usage:
  brainshift validate --suite default|short --out DIR [--no-elastix] [--sweep 2d] [--config FILE] [--set K=V]

Suites (each case generated from its seed; amplitude 0: the FE load as it is):
  default  12 colin27 cases: frontal, temporal and parietal, right and left hemisphere, FE
           and analytic truth (brainshift phantom --truth), amplitudes 4-10 mm
  short    2 ellipsoid cases (seconds each), for CI
Per case: the phantom (DIR/cases/<case>), its model (model.bsm there; build-model time is
the preop time), then ours (register, defaults), rigid (register --method rigid) and
elastix (MRI to B-mode, intraop/elastix_reference.h; --no-elastix: "not run"), each scored
by evaluate's path: vessel and tumor landmarks, structure (Table 6), and the dense error
against the true field over the brain. Every row is kept in DIR/results as it ends: a
rerun (after a kill, say) computes only the missing rows; DIR keeps the parameters of its
rows (parameters.yaml) and refuses a rerun with other ones. Writes DIR/validation.csv,
DIR/validation.md and DIR/validation.png, and prints the summary per method: % corrected =
per case 100 (before - after) / before, averaged over the cases, and the worst case; and
the realism checks: on the FE cases, rigid corrects 45-75% of the vessel shift in the
mean, no case under 20%, and the best rigid fit leaves at least 30% of the tumor shift; on
all cases, the MRA skeleton (the model's) recovers at least 70% of the true tree's length
in its crop box, and the Doppler skeleton (the product's extraction) 40-80% of it in the
sweep with at least 90% of its length within 1.5 mm of a true vessel
(OUT/results/<case>.skeletons.json).
With --sweep 2d the phantoms also get a freehand 2D sweep (phantom --sweep 2d; the 3D
volumes are the same), reconstructed once per case (reconstruct --case, into
DIR/cases/<case>/reconstructed), and two more rows per case, ours-2d and rigid-2d: the
registrations of the reconstructed volumes, scored the same way.
Every case also gets the row ours-true-vessels, a ceiling and not a method: ours with the
US vessels replaced by the phantom's true deformed tree inside the B-mode sweep, no noise
(register --us-vessels), scored the same way. What a perfect Doppler extraction would give
from this view; the landmarks beyond the view move only by the model's extrapolation.
And the row ours-shown-vessels, a second ceiling: the same with only the true tree's nodes
whose nearest Doppler voxel reaches the automatic threshold, what a perfect extraction of
what the Doppler shows would give (the vessels lost to dropouts and the wall filter left out).
Exit code 0 when every row is filled.
)";

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct SuiteCase {
  std::string kind;        // colin27 | ellipsoid
  int seed;
  std::string site;        // frontal | temporal | parietal
  std::string hemisphere;  // right | left
  std::string truth;       // fe | analytic
  double amplitude_mm;     // 0: the family's default
};

std::vector<SuiteCase> suite_cases(const std::string& name) {
  if (name == "default") {
    return {{"colin27", 1, "frontal", "right", "fe", 0},       {"colin27", 2, "temporal", "right", "fe", 0},
            {"colin27", 3, "parietal", "right", "fe", 0},      {"colin27", 1, "frontal", "left", "fe", 6},
            {"colin27", 2, "temporal", "left", "fe", 8},       {"colin27", 3, "parietal", "left", "fe", 10},
            {"colin27", 1, "frontal", "right", "analytic", 4}, {"colin27", 2, "temporal", "right", "analytic", 6},
            {"colin27", 3, "parietal", "right", "analytic", 8}, {"colin27", 1, "frontal", "left", "analytic", 10},
            {"colin27", 2, "temporal", "left", "analytic", 7}, {"colin27", 3, "parietal", "left", "analytic", 5}};
  }
  if (name == "short") {
    return {{"ellipsoid", 1, "frontal", "right", "fe", 0}, {"ellipsoid", 2, "temporal", "left", "analytic", 8}};
  }
  throw std::invalid_argument("unknown suite '" + name + "' (known: default, short)");
}

std::string case_name(const SuiteCase& c) {
  std::ostringstream o;
  o << c.kind << "-s" << c.seed << "-" << c.site << "-" << c.hemisphere << "-" << c.truth;
  if (c.amplitude_mm > 0) o << "-a" << c.amplitude_mm;
  return o.str();
}

const std::vector<std::string> kMethods = {"ours", "rigid", "elastix", "ours-true-vessels", "ours-shown-vessels"};
const std::vector<std::string> kSweepMethods = {"ours-2d", "rigid-2d"};  // with --sweep 2d

void write_json_atomically(const fs::path& path, const nlohmann::json& j) {
  const fs::path partial = path.string() + ".partial";
  {
    std::ofstream out(partial);
    out << j.dump(1) << "\n";
    if (!out) throw std::runtime_error("cannot write '" + partial.string() + "'");
  }
  fs::rename(partial, path);
}

nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

// One (case, method) row from a field.
nlohmann::json score_row(const CaseReference& reference, const VectorVolume& field, const std::string& status,
                         double intraop_s, double preop_s) {
  nlohmann::json row = score_json(score_case(reference, field));
  row["status"] = status;
  row["intraop_seconds"] = intraop_s;
  row["preop_seconds"] = preop_s;
  return row;
}

// Ours or rigid through `register`, into a scratch folder removed afterwards.
// method: ours or rigid, on the case's volumes, or ours-2d / rigid-2d on those reconstructed
// from its sweep into `reconstructed`, or ours-true-vessels: ours with the true deformed
// tree inside the case's B-mode sweep as the US vessels, or ours-shown-vessels: with the
// part of it the case's Doppler shows.
nlohmann::json register_row(const CaseManifest& manifest, const CaseReference& reference, const fs::path& bundle,
                            const fs::path& run_dir, const std::string& method, const std::vector<std::string>& pass,
                            double preop_s, const fs::path& reconstructed) {
  fs::remove_all(run_dir);
  const bool ours = method.starts_with("ours");
  std::vector<std::string> reg = {"--case", manifest.folder, "--bundle", bundle.string(), "--out", run_dir.string(),
                                  "--method", ours ? "biomechanical" : "rigid", "--accept-unconverged"};
  if (method.ends_with("-2d")) {
    reg.insert(reg.end(), {"--doppler", (reconstructed / "us_doppler.nii.gz").string(), "--bmode",
                           (reconstructed / "us_bmode.nii.gz").string()});
  }
  if (method == "ours-true-vessels") {
    reg.insert(reg.end(), {"--us-vessels", write_true_vessels_in_view(reference, run_dir).string()});
  }
  if (method == "ours-shown-vessels") {
    const ScalarVolume doppler = read_scalar_volume(manifest.path("doppler"));
    reg.insert(reg.end(), {"--us-vessels", write_true_vessels_shown(reference, doppler, run_dir).string()});
  }
  reg.insert(reg.end(), pass.begin(), pass.end());
  run_register(Arguments(reg));
  const RegistrationOutput output = read_registration_output(run_dir);
  const nlohmann::json& provenance = output.provenance;
  const std::string status = !ours ? "done" : provenance["registration"].value("status", "?");
  nlohmann::json row =
      score_row(reference, output.field_mm, status, provenance["intraop_seconds"].get<double>(), preop_s);
  fs::remove_all(run_dir);  // the figures are in the row; the volumes would fill the disk
  return row;
}

// The MRA and Doppler skeletons against the true tree (ground_truth.h: match_skeleton,
// 1.5 mm): the MRA's from the model inside its crop box (the tumor's bounding box grown by
// model.mra_crop_margin_mm) against the rest tree, the Doppler's (the product's
// extraction) inside the B-mode's swept region against the deformed tree.
nlohmann::json skeleton_row(const CaseManifest& manifest, const fs::path& bundle, const Parameters& parameters) {
  const nlohmann::json tree_json = read_json(manifest.path("vessel_tree"));
  SkeletonGraph before;
  for (const auto& p : tree_json["points_before"]) before.points_ras_mm.push_back({p[0], p[1], p[2]});
  for (const auto& e : tree_json["edges"]) before.edges.push_back({e[0], e[1]});

  const LabelVolume labels = read_label_volume(manifest.path("labels"));
  Eigen::Vector3d low = Eigen::Vector3d::Constant(1e9), high = Eigen::Vector3d::Constant(-1e9);
  for (std::int64_t k = 0; k < labels.size[2]; ++k)
    for (std::int64_t j = 0; j < labels.size[1]; ++j)
      for (std::int64_t i = 0; i < labels.size[0]; ++i) {
        if (labels.at(i, j, k) != parameters.labels.tumor) continue;
        const auto p = labels.ras_of_index(static_cast<double>(i), static_cast<double>(j), static_cast<double>(k));
        low = low.cwiseMin(Eigen::Vector3d(p[0], p[1], p[2]));
        high = high.cwiseMax(Eigen::Vector3d(p[0], p[1], p[2]));
      }
  low.array() -= parameters.model.mra_crop_margin_mm;
  high.array() += parameters.model.mra_crop_margin_mm;
  const auto in_crop = [&](const Eigen::Vector3d& p) {
    return (p.array() >= low.array()).all() && (p.array() <= high.array()).all();
  };
  const ModelBundle model = load_model_bundle(bundle.string());
  SkeletonGraph mra;
  const VesselSkeleton& v = model.model.vessels;
  for (Eigen::Index r = 0; r < v.points_mm.rows(); ++r) mra.points_ras_mm.push_back({v.points_mm(r, 0), v.points_mm(r, 1), v.points_mm(r, 2)});
  for (Eigen::Index e = 0; e < v.edges.rows(); ++e) mra.edges.push_back({v.edges(e, 0), v.edges(e, 1)});
  const SkeletonMatch m = match_skeleton(before, mra, in_crop, kSkeletonToleranceMm);

  const SkeletonMatch d = score_us_vessels(manifest, read_scalar_volume(manifest.path("doppler")),
                                          read_scalar_volume(manifest.path("bmode")), parameters);
  return {{"mra_tree_length_mm", m.true_length_mm}, {"mra_recall", m.recall},       {"mra_precision", m.precision},
          {"doppler_tree_length_mm", d.true_length_mm}, {"doppler_recall", d.recall}, {"doppler_precision", d.precision}};
}

// Sums over the scored rows of one method (not the "not run" ones).
struct MethodSummary {
  int rows = 0, converged = 0;
  double vessel_percent = 0, tumor_percent = 0, worst_vessel = 1e9, worst_tumor = 1e9, intraop_s = 0;
  int view_rows = 0;  // rows with a vessel-tree-in-view score
  double view_percent = 0, worst_view = 1e9;
};

std::string fixed(double v, int digits = 1) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(digits);
  o << v;
  return o.str();
}

}  // namespace

int run_validate(const Arguments& args) {
  args.check_known({"suite", "out", "no-elastix", "sweep", "config", "set"});
  const std::string sweep = args.get("sweep", "none");
  if (sweep != "none" && sweep != "2d") throw std::invalid_argument("--sweep " + sweep + " is not 2d (or none)");
  std::vector<std::string> methods = kMethods;
  if (sweep == "2d") methods.insert(methods.end(), kSweepMethods.begin(), kSweepMethods.end());
  if (!args.has("suite") || !args.has("out")) throw std::invalid_argument("validate needs --suite NAME and --out DIR");
  const std::string suite = args.get("suite", "");
  const std::vector<SuiteCase> cases = suite_cases(suite);
  const fs::path out(args.get("out", ""));
  fs::create_directories(out / "cases");
  fs::create_directories(out / "results");
  std::vector<std::string> pass;
  if (args.has("config")) pass.insert(pass.end(), {"--config", args.get("config", "")});
  for (const std::string& s : args.all("set")) pass.insert(pass.end(), {"--set", s});
  const Parameters parameters = load_parameters(args);
  // Rows and models are reused only under the parameters that made them.
  const std::string parameters_yaml = to_yaml(parameters);
  const fs::path parameters_file = out / "parameters.yaml";
  if (fs::exists(parameters_file)) {
    std::ifstream in(parameters_file);
    std::stringstream stored;
    stored << in.rdbuf();
    if (stored.str() != parameters_yaml) {
      throw std::invalid_argument("'" + out.string() + "' holds rows made with other parameters (" +
                                  parameters_file.string() + "); give another --out");
    }
  } else {
    std::ofstream(parameters_file) << parameters_yaml;
  }
  const auto suite_start = Clock::now();

  int computed = 0, cached = 0;
  for (std::size_t k = 0; k < cases.size(); ++k) {
    const SuiteCase& c = cases[k];
    const std::string name = case_name(c);
    const fs::path dir = out / "cases" / name;
    bool all_cached = true;
    for (const std::string& m : methods) all_cached = all_cached && fs::exists(out / "results" / (name + "." + m + ".json"));
    if (all_cached) {
      spdlog::info("[{}/{}] {}: every row cached", k + 1, cases.size(), name);
      cached += static_cast<int>(methods.size());
      continue;
    }
    // A case made without the sweep is made again with it (its other files come out the same).
    const bool needs_sweep = sweep == "2d" && fs::exists(dir / "case.json") &&
                             !read_case_manifest(dir.string()).files.count("sweep_bmode");
    if (!fs::exists(dir / "case.json") || needs_sweep) {
      const auto t = Clock::now();
      std::vector<std::string> phantom = {c.kind,     "--seed",  std::to_string(c.seed), "--site", c.site,
                                          "--hemisphere", c.hemisphere, "--truth", c.truth,  "--out",  dir.string()};
      if (c.amplitude_mm > 0) phantom.insert(phantom.end(), {"--amplitude", fixed(c.amplitude_mm, 3)});
      if (sweep == "2d") phantom.insert(phantom.end(), {"--sweep", "2d"});
      run_phantom(Arguments(phantom));
      spdlog::info("[{}/{}] {}: phantom {:.1f} s", k + 1, cases.size(), name, seconds_since(t));
    }
    const fs::path bundle = dir / "model.bsm", preop_file = dir / "preop.json";
    if (!fs::exists(bundle) || !fs::exists(preop_file)) {
      const auto t = Clock::now();
      std::vector<std::string> build = {"--case", dir.string(), "--out", bundle.string()};
      build.insert(build.end(), pass.begin(), pass.end());
      run_build_model(Arguments(build));
      write_json_atomically(preop_file, {{"preop_seconds", seconds_since(t)}});
      spdlog::info("[{}/{}] {}: model {:.1f} s", k + 1, cases.size(), name, seconds_since(t));
    }
    const double preop_s = read_json(preop_file)["preop_seconds"].get<double>();
    const CaseManifest manifest = read_case_manifest(dir.string());
    const CaseReference reference = read_case_reference(manifest, parameters);
    const fs::path reconstructed = dir / "reconstructed";
    if (sweep == "2d" && !fs::exists(reconstructed / "us_doppler.nii.gz")) {
      const auto t = Clock::now();
      std::vector<std::string> reconstruct = {"--case", dir.string(), "--out", reconstructed.string()};
      reconstruct.insert(reconstruct.end(), pass.begin(), pass.end());
      run_reconstruct(Arguments(reconstruct));
      spdlog::info("[{}/{}] {}: sweep reconstructed in {:.1f} s", k + 1, cases.size(), name, seconds_since(t));
    }
    for (const std::string& m : methods) {
      const fs::path row_file = out / "results" / (name + "." + m + ".json");
      if (fs::exists(row_file)) {
        ++cached;
        continue;
      }
      const auto t = Clock::now();
      nlohmann::json row;
      if (m == "elastix") {
        if (args.has("no-elastix")) {
          row = {{"status", "not run"}};
        } else {
          const ElastixResult e =
              run_elastix_reference(read_scalar_volume(manifest.path("mri")), read_scalar_volume(manifest.path("bmode")));
          row = score_row(reference, e.forward_displacement_mm, "done", e.seconds, 0);
        }
      } else {
        row = register_row(manifest, reference, bundle, out / "runs" / (name + "." + m), m, pass, preop_s, reconstructed);
      }
      write_json_atomically(row_file, row);
      ++computed;
      spdlog::info("[{}/{}] {}: {} {} in {:.1f} s", k + 1, cases.size(), name, m, row["status"].get<std::string>(),
                   seconds_since(t));
    }
  }

  // The skeletons against the true tree, once per case (cached like the rows).
  for (const SuiteCase& c : cases) {
    const std::string name = case_name(c);
    const fs::path file = out / "results" / (name + ".skeletons.json");
    if (fs::exists(file) || !fs::exists(out / "cases" / name / "model.bsm")) continue;
    write_json_atomically(file, skeleton_row(read_case_manifest((out / "cases" / name).string()),
                                             out / "cases" / name / "model.bsm", parameters));
  }

  // The tables, from the rows on disk, in suite order.
  std::ofstream csv(out / "validation.csv");
  csv << "case,method,status,vessel_before_mm,vessel_after_mm,vessel_corrected_percent,tumor_before_mm,tumor_after_mm,"
         "tumor_corrected_percent,structure_after_mm,field_before_mm,field_after_mm,intraop_seconds,preop_seconds,"
         "vessel_view_nodes,vessel_view_before_mm,vessel_view_after_mm,vessel_view_corrected_percent\n";
  std::ofstream md(out / "validation.md");
  md << "| case | method | status | vessel before / after mm (% corrected) | vessel tree in US view before / after mm "
        "(% corrected) | tumor before / after mm (% corrected) | structure after mm | field before / after mm | intraop s | "
        "preop s |\n|---|---|---|---|---|---|---|---|---|---|\n";
  std::map<std::string, MethodSummary> summary;
  std::vector<double> rigid_fe_vessel, fe_rigid_floor;
  bool complete = true;
  for (const SuiteCase& c : cases) {
    const std::string name = case_name(c);
    for (const std::string& m : methods) {
      const fs::path row_file = out / "results" / (name + "." + m + ".json");
      MethodSummary& s = summary[m];
      if (!fs::exists(row_file)) {
        complete = false;
        csv << name << "," << m << ",missing\n";
        md << "| " << name << " | " << m << " | missing | | | | | | | |\n";
        continue;
      }
      const nlohmann::json r = read_json(row_file);
      const std::string status = r["status"].get<std::string>();
      if (status == "not run") {
        csv << name << "," << m << ",not run\n";
        md << "| " << name << " | " << m << " | not run | | | | | | | |\n";
        continue;
      }
      const auto num = [&](const char* key) { return r.contains(key) ? r[key].get<double>() : 0.0; };
      const double vessel_pct = num("vessel_corrected_percent"), tumor_pct = num("tumor_corrected_percent");
      ++s.rows;
      s.converged += status == "converged" || status == "done";
      s.vessel_percent += vessel_pct;
      s.tumor_percent += tumor_pct;
      s.worst_vessel = std::min(s.worst_vessel, vessel_pct);
      s.worst_tumor = std::min(s.worst_tumor, tumor_pct);
      s.intraop_s += num("intraop_seconds");
      const bool view = r.contains("vessel_view_corrected_percent");
      const double view_pct = num("vessel_view_corrected_percent");
      if (view) {
        ++s.view_rows;
        s.view_percent += view_pct;
        s.worst_view = std::min(s.worst_view, view_pct);
      }
      if (m == "rigid" && c.truth == "fe") rigid_fe_vessel.push_back(vessel_pct);
      csv << name << "," << m << "," << status << "," << num("vessel_before_mm") << "," << num("vessel_after_mm") << ","
          << vessel_pct << "," << num("tumor_before_mm") << "," << num("tumor_after_mm") << "," << tumor_pct << ","
          << num("structure_after_mm") << "," << num("field_before_mm") << "," << num("field_after_mm") << ","
          << num("intraop_seconds") << "," << num("preop_seconds") << ",";
      if (view) {
        csv << num("vessel_view_nodes") << "," << num("vessel_view_before_mm") << "," << num("vessel_view_after_mm") << ","
            << view_pct;
      } else {
        csv << ",,,";
      }
      csv << "\n";
      md << "| " << name << " | " << m << " | " << status << " | " << fixed(num("vessel_before_mm"), 2) << " / "
         << fixed(num("vessel_after_mm"), 2) << " (" << fixed(vessel_pct) << "%) | "
         << (view ? fixed(num("vessel_view_before_mm"), 2) + " / " + fixed(num("vessel_view_after_mm"), 2) + " (" +
                        fixed(view_pct) + "%)"
                  : std::string("-"))
         << " | " << fixed(num("tumor_before_mm"), 2)
         << " / " << fixed(num("tumor_after_mm"), 2) << " (" << fixed(tumor_pct) << "%) | "
         << fixed(num("structure_after_mm"), 2) << " | " << fixed(num("field_before_mm"), 2) << " / "
         << fixed(num("field_after_mm"), 2) << " | " << fixed(num("intraop_seconds"), 2) << " | "
         << fixed(num("preop_seconds"), 1) << " |\n";
    }
    if (c.truth == "fe" && fs::exists(out / "cases" / name / "case.json")) {
      const nlohmann::json j = read_json(out / "cases" / name / "case.json");
      fe_rigid_floor.push_back(j["best_rigid_tumor_mm"].get<double>() / j["initial_tumor_mm"].get<double>());
    }
  }
  csv.close();
  std::ostringstream lines;
  for (const std::string& m : methods) {
    const MethodSummary& s = summary[m];
    const int rows = s.rows;
    if (rows == 0) {
      lines << m << ": not run\n";
      continue;
    }
    lines << m
          << (m == "ours-true-vessels"    ? " (a ceiling: the true vessels in the US view instead of the extraction)"
              : m == "ours-shown-vessels" ? " (a ceiling: the true vessels where the Doppler shows them)"
                                          : "")
          << ": " << rows << " cases, vessel " << fixed(s.vessel_percent / rows) << "% corrected (worst "
          << fixed(s.worst_vessel) << "%), tumor " << fixed(s.tumor_percent / rows) << "% (worst " << fixed(s.worst_tumor)
          << "%), " << s.converged << " " << (m.starts_with("ours") ? "converged" : "done") << ", intraop "
          << fixed(s.intraop_s / rows, 2) << " s mean";
    if (s.view_rows > 0) {
      lines << "; vessel tree in US view " << fixed(s.view_percent / s.view_rows) << "% (worst " << fixed(s.worst_view)
            << "%) over " << s.view_rows << " cases";
    }
    lines << "\n";
  }
  if (!rigid_fe_vessel.empty()) {
    double mean = 0, worst = 1e9;
    for (double v : rigid_fe_vessel) mean += v / rigid_fe_vessel.size(), worst = std::min(worst, v);
    lines << "realism (FE cases): rigid corrects " << fixed(mean) << "% of the vessel shift in the mean (target 45-75%: "
          << (mean >= 45 && mean <= 75 ? "met" : "NOT met") << "), worst case " << fixed(worst) << "% (target >= 20%: "
          << (worst >= 20 ? "met" : "NOT met") << ")\n";
  }
  if (!fe_rigid_floor.empty()) {
    const double least = *std::min_element(fe_rigid_floor.begin(), fe_rigid_floor.end());
    lines << "realism (FE cases): the best rigid fit leaves at least " << fixed(100 * least)
          << "% of the tumor shift (target >= 30%: " << (least >= 0.3 ? "met" : "NOT met") << ")\n";
  }
  double mra_recall = 0, doppler_recall = 0, doppler_precision = 0;
  int skeletons = 0;
  for (const SuiteCase& c : cases) {
    const fs::path file = out / "results" / (case_name(c) + ".skeletons.json");
    if (!fs::exists(file)) continue;
    const nlohmann::json k = read_json(file);
    mra_recall += k["mra_recall"].get<double>();
    doppler_recall += k["doppler_recall"].get<double>();
    doppler_precision += k["doppler_precision"].get<double>();
    ++skeletons;
  }
  if (skeletons > 0) {
    mra_recall /= skeletons, doppler_recall /= skeletons, doppler_precision /= skeletons;
    lines << "realism (all cases): the MRA skeleton recovers " << fixed(100 * mra_recall)
          << "% of the tree length in its crop box (target >= 70%: " << (mra_recall >= 0.7 ? "met" : "NOT met")
          << "); the Doppler skeleton " << fixed(100 * doppler_recall) << "% in the sweep (target 40-80%: "
          << (doppler_recall >= 0.4 && doppler_recall <= 0.8 ? "met" : "NOT met") << "), "
          << fixed(100 * doppler_precision) << "% of its points within 1.5 mm of a true vessel (target >= 90%: "
          << (doppler_precision >= 0.9 ? "met" : "NOT met") << ")\n";
  }
  md << "\n" << lines.str();
  md.close();
  std::istringstream summary_lines(lines.str());
  for (std::string line; std::getline(summary_lines, line);) spdlog::info("{}", line);
  spdlog::info("suite {}: {} rows computed, {} cached, {:.1f} s; {}", suite, computed, cached, seconds_since(suite_start),
               (out / "validation.md").string());

  const std::string script = std::string(BRAINSHIFT_SOURCE_DIR) + "/scripts/plot_validation.py";
  const std::string command = "/usr/bin/python3 '" + script + "' '" + (out / "validation.csv").string() + "' '" +
                              (out / "validation.png").string() + "'";
  if (std::system(command.c_str()) != 0) spdlog::warn("no chart drawn ({} failed); the tables are written", command);
  if (!complete) spdlog::error("validation rows missing: see {}", (out / "validation.md").string());
  return complete ? 0 : 1;
}

}  // namespace brainshift::cli
