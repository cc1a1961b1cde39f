#include "cli/localization_sweep.h"

#include "cli/build_model_command.h"
#include "cli/case_scoring.h"
#include "cli/register_command.h"
#include "imaging/image_io.h"
#include "intraop/ground_truth.h"
#include "preop/case_manifest.h"

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>

namespace brainshift::cli {
namespace {

namespace fs = std::filesystem;

struct Method {
  std::string name;
  std::vector<std::string> register_args;
};

const std::vector<Method>& methods() {
  static const std::vector<Method> list = {
      {"ours", {"--method", "biomechanical"}},
      {"ours-follow", {"--method", "biomechanical", "--set", "intraop.rigid_prealign=0"}},
      {"rigid", {"--method", "rigid"}}};
  return list;
}

// The outward unit normal of the case's craniotomy (its craniotomy.json, RAS).
Eigen::Vector3d craniotomy_normal(const CaseManifest& manifest) {
  std::ifstream in(manifest.path("craniotomy"));
  const nlohmann::json j = nlohmann::json::parse(in);
  const auto& n = j.at("normal");
  const Eigen::Vector3d normal(n.at(0).get<double>(), n.at(1).get<double>(), n.at(2).get<double>());
  if (!(normal.norm() > 0.5)) {
    throw std::invalid_argument("craniotomy normal of '" + manifest.folder + "' is not a direction");
  }
  return normal.normalized();
}

// The volume moved rigidly by offset_ras_mm: its index-to-RAS translation shifted.
ScalarVolume moved(ScalarVolume volume, const Eigen::Vector3d& offset_ras_mm) {
  for (int r = 0; r < 3; ++r) volume.X_ras_ijk[4 * r + 3] += offset_ras_mm[r];
  return volume;
}

// The field minus a constant vector: scored against the truth, it is the field scored
// against the truth moved by that vector.
VectorVolume minus(VectorVolume field_ras_mm, const Eigen::Vector3d& offset_ras_mm) {
  for (auto& u : field_ras_mm.voxels) {
    for (int c = 0; c < 3; ++c) u[c] -= static_cast<float>(offset_ras_mm[c]);
  }
  return field_ras_mm;
}

struct Run {
  std::string status;                           // the solve's status, or "rigid"
  std::optional<double> footprint_elevation_mm;  // as measured (provenance registration.localization;
                                                 // the rigid method has none)
  bool suspected = false, prealigned = false;
  FieldScore calibration;             // against the truth
  FieldScore patient_registration;    // against the truth moved by the offset
};

struct Mean {
  int runs = 0, suspected = 0, unconverged = 0;
  double vessel_mm = 0, tumor_mm = 0, worst_vessel_mm = 0;
  double vessel_e_mm = 0, tumor_e_mm = 0, worst_vessel_e_mm = 0;
  void add(const Run& r) {
    ++runs;
    suspected += r.suspected;
    unconverged += r.status != "converged" && r.status != "rigid";
    vessel_mm += r.calibration.vessel.after.mean_mm;
    tumor_mm += r.calibration.tumor.after.mean_mm;
    worst_vessel_mm = std::max(worst_vessel_mm, r.calibration.vessel.after.mean_mm);
    vessel_e_mm += r.patient_registration.vessel.after.mean_mm;
    tumor_e_mm += r.patient_registration.tumor.after.mean_mm;
    worst_vessel_e_mm = std::max(worst_vessel_e_mm, r.patient_registration.vessel.after.mean_mm);
  }
};

}  // namespace

int run_localization_sweep(const Arguments& args) {
  args.check_known({"case", "out", "offsets-mm", "config", "set"});
  if (!args.has("case") || !args.has("out")) {
    throw std::invalid_argument("sweep localization needs --case DIR (repeatable) and --out DIR");
  }
  const std::vector<double> offsets_mm = args.get_doubles("offsets-mm", "0,6,9");
  for (double o : offsets_mm) {
    if (!(std::abs(o) <= 50)) throw std::invalid_argument("--offsets-mm: " + std::to_string(o) + " is not in [-50, 50]");
  }
  const fs::path out(args.get("out", ""));
  fs::create_directories(out);
  std::vector<std::string> pass;
  if (args.has("config")) pass.insert(pass.end(), {"--config", args.get("config", "")});
  for (const std::string& s : args.all("set")) pass.insert(pass.end(), {"--set", s});

  std::ofstream runs_csv(out / "localization_runs.csv");
  runs_csv << "offset_mm,case,method,status,footprint_elevation_mm,suspected,prealigned,vessel_before_mm,vessel_mm,"
              "tumor_before_mm,tumor_mm,vessel_before_e_mm,vessel_e_mm,tumor_before_e_mm,tumor_e_mm\n";
  std::ofstream csv(out / "localization.csv");
  csv << "offset_mm,method,cases,suspected,unconverged,vessel_mm,worst_vessel_mm,tumor_mm,vessel_e_mm,"
         "worst_vessel_e_mm,tumor_e_mm,vessel_before_mm,tumor_before_mm,vessel_before_e_mm,tumor_before_e_mm\n";

  for (double offset_mm : offsets_mm) {
    std::vector<Mean> means(methods().size());
    double vessel_before = 0, tumor_before = 0, vessel_before_e = 0, tumor_before_e = 0;
    for (const std::string& case_dir : args.all("case")) {
      const CaseManifest manifest = read_case_manifest(case_dir);
      const std::string& name = manifest.folder_name;
      const CaseTruth truth = read_landmarks_json(manifest.path("landmarks"));
      const Eigen::Vector3d offset = offset_mm * craniotomy_normal(manifest);
      fs::path bundle = fs::path(case_dir) / "model.bsm";
      if (!fs::exists(bundle)) {
        bundle = out / "bundles" / (name + ".bsm");
        if (!fs::exists(bundle)) {
          fs::create_directories(bundle.parent_path());
          std::vector<std::string> build = {"--case", case_dir, "--out", bundle.string()};
          build.insert(build.end(), pass.begin(), pass.end());
          run_build_model(Arguments(build));
        }
      }
      const fs::path volumes = out / "volumes" / name;
      fs::create_directories(volumes);
      const std::string doppler = (volumes / "us_doppler.nii.gz").string(), bmode = (volumes / "us_bmode.nii.gz").string();
      write_volume(doppler, moved(read_scalar_volume(manifest.path("doppler")), offset));
      write_volume(bmode, moved(read_scalar_volume(manifest.path("bmode")), offset));
      std::optional<FieldScore> before_e;  // no correction, read as a patient registration error
      for (std::size_t k = 0; k < methods().size(); ++k) {
        const Method& m = methods()[k];
        const fs::path run_dir = out / "runs" / name;
        fs::remove_all(run_dir);
        std::vector<std::string> reg = {"--case", case_dir,  "--bundle", bundle.string(), "--doppler", doppler,
                                        "--bmode", bmode,    "--out",    run_dir.string(), "--accept-unconverged"};
        reg.insert(reg.end(), pass.begin(), pass.end());
        reg.insert(reg.end(), m.register_args.begin(), m.register_args.end());
        run_register(Arguments(reg));
        const RegistrationOutput output = read_registration_output(run_dir);
        const nlohmann::json& registration = output.provenance["registration"];
        Run r;
        r.status = m.name == "rigid" ? "rigid" : registration.value("status", "?");
        if (registration.contains("localization")) {
          r.footprint_elevation_mm = registration["localization"]["footprint_elevation_mm"].get<double>();
          r.suspected = registration["localization"]["suspected"].get<bool>();
          r.prealigned = registration["localization"]["prealigned"].get<bool>();
        }
        if (!before_e) {
          // The truth moved by the offset against the preop positions: the field 0 - offset.
          VectorVolume zero = output.field_mm;
          std::fill(zero.voxels.begin(), zero.voxels.end(), std::array<float, 3>{0, 0, 0});
          before_e = score_field(truth, minus(std::move(zero), offset));
        }
        r.calibration = score_field(truth, output.field_mm);
        r.patient_registration = score_field(truth, minus(output.field_mm, offset));
        fs::remove_all(run_dir);  // the figures are in the CSVs; the volumes would fill the disk
        means[k].add(r);
        runs_csv << offset_mm << "," << name << "," << m.name << "," << r.status << ","
                 << (r.footprint_elevation_mm ? std::to_string(*r.footprint_elevation_mm) : std::string()) << ","
                 << r.suspected << "," << r.prealigned << "," << r.calibration.vessel.before.mean_mm << ","
                 << r.calibration.vessel.after.mean_mm << "," << r.calibration.tumor.before.mean_mm << ","
                 << r.calibration.tumor.after.mean_mm << "," << before_e->vessel.after.mean_mm << ","
                 << r.patient_registration.vessel.after.mean_mm << "," << before_e->tumor.after.mean_mm << ","
                 << r.patient_registration.tumor.after.mean_mm << "\n";
        runs_csv.flush();
        if (k == 0) {
          vessel_before += r.calibration.vessel.before.mean_mm;
          tumor_before += r.calibration.tumor.before.mean_mm;
          vessel_before_e += before_e->vessel.after.mean_mm;
          tumor_before_e += before_e->tumor.after.mean_mm;
        }
      }
      fs::remove_all(volumes);
    }
    for (std::size_t k = 0; k < methods().size(); ++k) {
      const Mean& s = means[k];
      const double n = s.runs;
      csv << offset_mm << "," << methods()[k].name << "," << s.runs << "," << s.suspected << "," << s.unconverged << ","
          << s.vessel_mm / n << "," << s.worst_vessel_mm << "," << s.tumor_mm / n << "," << s.vessel_e_mm / n << ","
          << s.worst_vessel_e_mm << "," << s.tumor_e_mm / n << "," << vessel_before / n << "," << tumor_before / n << ","
          << vessel_before_e / n << "," << tumor_before_e / n << "\n";
      spdlog::info("offset {:4.1f} mm  {:<11} {} of {} flagged, {} not converged; against the truth vessel {:.2f} mm "
                   "(worst {:.2f}), tumor {:.2f} mm (before {:.2f} / {:.2f}); against the truth moved with the data "
                   "vessel {:.2f} mm (worst {:.2f}), tumor {:.2f} mm (before {:.2f} / {:.2f})",
                   offset_mm, methods()[k].name, s.suspected, s.runs, s.unconverged, s.vessel_mm / n,
                   s.worst_vessel_mm, s.tumor_mm / n, vessel_before / n, tumor_before / n, s.vessel_e_mm / n,
                   s.worst_vessel_e_mm, s.tumor_e_mm / n, vessel_before_e / n, tumor_before_e / n);
    }
    csv.flush();
  }
  spdlog::info("localization sweep: {} and {}", (out / "localization.csv").string(),
               (out / "localization_runs.csv").string());
  return 0;
}

}  // namespace brainshift::cli
