#include "cli/register_command.h"

#include "core/registration_engine.h"
#include "imaging/image_io.h"
#include "intraop/ground_truth.h"
#include "intraop/intraop_outputs.h"
#include "intraop/intraop_registration.h"
#include "intraop/provenance.h"
#include "intraop/us_extraction.h"
#include "preop/case_manifest.h"
#include "preop/model_bundle.h"
#include "preop/vtk_files.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace brainshift::cli {

const char* const kRegisterHelp = R"(brainshift register - correct the brain shift from one tracked US acquisition (paper §5.2, §6)

Usage:
  brainshift register --case DIR [--out DIR] [options]
  brainshift register --bundle FILE --doppler FILE --bmode FILE --out DIR [options]

Extracts the vessels (Doppler) and the probe footprint (B-mode), finds the craniotomy,
deforms the model bundle's brain by the constraint-based solve, and writes into the output
folder: displacement_field.nii (forward field u on the MRI grid: x -> x + u(x); vector
components LPS, as ITK writes them), grid_transform.nii (the same deformation as a 3D Slicer
grid transform: put the preop MRI or markups under it), warped_mri.nii, warped_labels.nii,
warped_<NAME>.nii for each --warp, deformed_mesh.vtu, deformed_surface.vtp,
deformed_vessels.vtp, deformed_tumor.vtp, the US data: us_vessels.vtp (skeleton),
us_vessel_points.vtp (the points the vessel rows pull, decimated and centred),
us_footprint.vtp (RAS), and provenance.json (checksums,
parameters, stage timings, solve report, warnings). Nothing is written when it fails, nor
when the solve does not converge (exit code 1 with the solver's reason) unless
--accept-unconverged asks for the outputs anyway (exit code 3, the status in provenance.json).

A probe footprint more than intraop.footprint_outside_limit_mm (2 mm) outside the preop
brain surface means mislocated US data (tracking, probe calibration or patient
registration): a warning says so, and at intraop.rigid_prealign = 2 (the default) the data
are rigidly pre-aligned to the model first, so the result follows them rigidly (right for a
patient registration error, wrong for a calibration error; 0 never pre-aligns, 1 always).

Options:
  --case DIR          case folder (case.json with roles doppler, bmode); bundle DIR/model.bsm,
                      output DIR/registration (or DIR/registration-rigid) unless given
  --bundle FILE       model bundle from build-model
  --doppler FILE      Doppler US volume (its index-to-RAS includes the probe pose); with
                      --case, replaces the case's
  --bmode FILE        B-mode US volume (0 outside the swept region); with --case, replaces
                      the case's
  --out DIR           output folder
  --method M          biomechanical (default) or rigid (trimmed ICP of the US vessels to the
                      MRA skeleton: the baseline of Reinertsen et al. 2014)
  --warp NAME=FILE    another preop volume to warp (repeatable)
  --us-vessels FILE   US vessel centrelines given instead of the Doppler extraction, as JSON
                      {"points_after": [[r, a, s], ...], "edges": [[i, j], ...]} (RAS mm; the
                      format of a phantom's vessel_tree.json); --doppler is then not needed
  --continue-from DIR start the solve from a previous registration's result (its output
                      folder: deformed_mesh.vtu and provenance.json), as a console's
                      ContinueFromLast does; refused unless DIR was registered with this
                      bundle and converged
  --accept-unconverged  write the outputs of a solve that did not converge (exit code 3)
  --json              print a summary as JSON on stdout
  --config FILE       parameter file (default config/brainshift.yaml)
  --set KEY=VALUE     override one parameter, e.g. --set intraop.doppler_threshold=40
Parameters that change the model (labels.*, model.*, material.*) are taken from the bundle.
)";

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

// The node positions of the converged registration in `folder`, made with the bundle of
// `bundle_sha256` (its provenance says which).
Positions previous_result_positions(const std::filesystem::path& folder, const std::string& bundle_sha256,
                                    const TetMesh& mesh) {
  const std::filesystem::path provenance_path = folder / "provenance.json";
  std::ifstream in(provenance_path);
  if (!in) throw std::invalid_argument("--continue-from: no provenance '" + provenance_path.string() + "'");
  const nlohmann::json p = nlohmann::json::parse(in, nullptr, false);
  if (!p.is_object() || !p.contains("bundle") || !p.contains("registration"))
    throw std::invalid_argument("--continue-from: '" + provenance_path.string() + "' is not a registration's provenance");
  const std::string used = p["bundle"].value("sha256", "");
  if (used != bundle_sha256)
    throw std::invalid_argument("--continue-from: '" + folder.string() + "' was registered with bundle " + used +
                                ", not this one (" + bundle_sha256 + ")");
  const std::string status = p["registration"].value("status", "");
  if (status != "converged")
    throw std::invalid_argument("--continue-from: the registration in '" + folder.string() + "' ended " + status +
                                ", not converged: no equilibrium to continue from");
  return read_vtu_positions((folder / "deformed_mesh.vtu").string(), mesh);
}

}  // namespace

int run_register(const Arguments& args) {
  args.check_known({"case", "bundle", "doppler", "bmode", "out", "method", "warp", "us-vessels", "continue-from",
                    "accept-unconverged", "json", "config", "set"});
  const auto load_start = Clock::now();
  Parameters parameters = load_parameters(args);
  const RegistrationMethod method = registration_method_from_string(args.get("method", "biomechanical"));
  std::map<std::string, std::string> paths;
  std::string bundle_path = args.get("bundle", ""), out = args.get("out", "");
  if (args.has("case")) {
    const CaseManifest manifest = read_case_manifest(args.get("case", ""));
    // --doppler / --bmode replace the case's volumes (e.g. reconstructed from its 2D sweep).
    paths["bmode"] = args.has("bmode") ? args.get("bmode", "") : manifest.path("bmode");
    if (!args.has("us-vessels")) paths["doppler"] = args.has("doppler") ? args.get("doppler", "") : manifest.path("doppler");
    if (bundle_path.empty()) bundle_path = (std::filesystem::path(manifest.folder) / "model.bsm").string();
    if (out.empty())
      out = (std::filesystem::path(manifest.folder) /
             (method == RegistrationMethod::kRigid ? "registration-rigid" : "registration")).string();
  } else {
    for (const char* role : {"doppler", "bmode"}) {
      if (std::string(role) == "doppler" && args.has("us-vessels")) continue;
      if (!args.has(role)) throw std::invalid_argument(std::string("missing --") + role + " (or give --case DIR)");
      paths[role] = args.get(role, "");
    }
  }
  if (bundle_path.empty()) throw std::invalid_argument("missing --bundle FILE (or give --case DIR)");
  if (out.empty()) throw std::invalid_argument("missing --out DIR");
  std::vector<std::pair<std::string, ScalarVolume>> extra;
  for (const std::string& w : args.all("warp")) {
    const auto eq = w.find('=');
    if (eq == std::string::npos || eq == 0) throw std::invalid_argument("--warp '" + w + "' is not NAME=FILE");
    const std::string name = w.substr(0, eq);
    if (name.find_first_of("/\\. ") != std::string::npos)
      throw std::invalid_argument("--warp name '" + name + "' must not contain '/', '\\', '.' or spaces");
    paths["warp:" + name] = w.substr(eq + 1);
    extra.emplace_back(name, read_scalar_volume(w.substr(eq + 1)));
  }

  ProvenanceInputs provenance;
  const ModelBundle bundle = load_model_bundle(bundle_path, &provenance.bundle_sha256);
  // Model-changing parameters come from the bundle (its compliance was computed with them).
  parameters.labels = bundle.parameters.labels;
  parameters.model = bundle.parameters.model;
  parameters.material = bundle.parameters.material;
  CaseTruth given;  // --us-vessels
  if (args.has("us-vessels")) {
    paths["us_vessels"] = args.get("us-vessels", "");
    read_vessel_tree_json(paths["us_vessels"], &given);
  }
  Positions start_mm(0, 3);  // --continue-from: a previous result's node positions; empty: rest
  if (args.has("continue-from")) {
    if (method != RegistrationMethod::kBiomechanical)
      throw std::invalid_argument("--continue-from goes with the biomechanical method, not " + to_string(method));
    const std::filesystem::path from(args.get("continue-from", ""));
    paths["continue_from"] = (from / "deformed_mesh.vtu").string();
    start_mm = previous_result_positions(from, provenance.bundle_sha256, bundle.model.mesh);
  }
  const ScalarVolume doppler = args.has("us-vessels") ? ScalarVolume{} : read_scalar_volume(paths["doppler"]);
  const ScalarVolume bmode = read_scalar_volume(paths["bmode"]);
  const RegistrationEngine engine(bundle.model, bundle.compliance);
  provenance.case_id = bundle.case_id;
  provenance.bundle_path = bundle_path;
  for (const auto& [role, path] : paths) provenance.input_sha256[role] = file_sha256(path);
  provenance.load_seconds = seconds_since(load_start);
  spdlog::info("loaded bundle {} (case {}), Doppler and B-mode volumes, engine ready in {:.2f} s", bundle_path,
               bundle.case_id, provenance.load_seconds);

  const auto intraop_start = Clock::now();
  const UsExtraction extraction = args.has("us-vessels")
                                      ? extract_us_data(given.vessel_tree_after, bmode, parameters)
                                      : extract_us_data(doppler, bmode, parameters);
  for (const TimedStage& s : extraction.stages) spdlog::info("{:<11} {:6.3f} s  {}", s.name, s.seconds, s.summary);
  const IntraopResult result = register_intraop(engine, extraction.data, parameters, method, start_mm);
  for (const TimedStage& s : result.stages) spdlog::info("{:<11} {:6.3f} s  {}", s.name, s.seconds, s.summary);
  for (const std::string& w : result.warnings) spdlog::warn("{}", w);
  const bool unconverged = method == RegistrationMethod::kBiomechanical && !result.solve.converged();
  if (unconverged && !args.has("accept-unconverged")) {
    throw std::runtime_error("the registration did not converge (" + to_string(result.solve.status) + ": " +
                             result.solve.message + "); nothing written (--accept-unconverged writes the outputs)");
  }
  const IntraopOutputs outputs = compute_intraop_outputs(bundle, extraction, result, parameters, extra);
  for (const TimedStage& s : outputs.stages) spdlog::info("{:<11} {:6.3f} s  {}", s.name, s.seconds, s.summary);
  const auto write_start = Clock::now();
  write_intraop_outputs(out, bundle, outputs, [&](double write_s) {
    return provenance_json(provenance, parameters, extraction, result, outputs, write_s);
  });
  const double write_seconds = seconds_since(write_start);
  const double intraop_s = seconds_since(intraop_start);
  spdlog::info("{:<11} {:6.3f} s  outputs in {}", "write", write_seconds, out);
  spdlog::info("intraop time {:.2f} s (volumes loaded to outputs written), {} method", intraop_s, to_string(method));

  if (args.has("json")) {
    nlohmann::json j = {{"out", out},
                        {"method", to_string(method)},
                        {"intraop_seconds", intraop_s},
                        {"write_seconds", write_seconds},
                        {"load_seconds", provenance.load_seconds},
                        {"warnings", result.warnings},
                        {"too_sparse", result.too_sparse}};
    if (method == RegistrationMethod::kBiomechanical) {
      j["status"] = to_string(result.solve.status);
      j["localization_suspected"] = result.localization_suspected;
      j["prealigned"] = result.prealigned;
    }
    std::printf("%s\n", j.dump(2).c_str());
  }
  if (unconverged) spdlog::warn("outputs of an unconverged solve written on request (--accept-unconverged)");
  return unconverged ? kExitUnconverged : 0;
}

}  // namespace brainshift::cli
