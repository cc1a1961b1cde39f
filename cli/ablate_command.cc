#include "cli/ablate_command.h"

#include "cli/case_scoring.h"
#include "cli/register_command.h"
#include "imaging/image_io.h"
#include "intraop/ground_truth.h"
#include "preop/case_manifest.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace brainshift::cli {

const char* const kAblateHelp = R"(brainshift ablate - what each constraint contributes, on one case

Usage:
  brainshift ablate --case DIR [--out DIR] [--json] [--config FILE] [--set K=V]

Registers the case four times with its model (DIR/model.bsm, from build-model):
  footprint+dura  probe (beta) and dura rows, no vessel rows  (constraints.vessel_rows=0)
  vessels+dura    vessel (Phi) and dura rows, no probe rows   (constraints.probe_rows=0)
  all             every row, the default
  rigid           the rigid vessel ICP (register --method rigid)
and twice more when the case is a phantom (a vessel_tree and a bmode):
  true-vessels    every row, the US vessels replaced by the true deformed tree inside the
                  B-mode sweep (register --us-vessels): a ceiling, what a perfect Doppler
                  extraction would give from this view
  shown-vessels   the same with only the tree's nodes whose nearest Doppler voxel reaches
                  the automatic threshold: a perfect extraction of what the Doppler shows
and prints, for each, the solve status, the rows of each kind, and the residuals scored as
`evaluate` scores them: vessel and tumor landmarks (mean mm, % corrected), the true vessel
tree's nodes in the US view (when the case has them), structure, and the dense error
against the true field when the case has one. Outputs of each run go to
OUT/<name> (default DIR/ablation); a solve that does not converge is scored and marked.
)";

namespace {

namespace fs = std::filesystem;

struct Variant {
  std::string name;
  std::string method;
  std::vector<std::string> overrides;
  enum class UsVessels { kExtracted, kTrueInView, kTrueShown } us_vessels = UsVessels::kExtracted;
  // kTrueInView: write_true_vessels_in_view, kTrueShown: write_true_vessels_shown
};

}  // namespace

int run_ablate(const Arguments& args) {
  args.check_known({"case", "out", "json", "config", "set"});
  if (!args.has("case")) throw std::invalid_argument("ablate needs --case DIR");
  const CaseManifest manifest = read_case_manifest(args.get("case", ""));
  const fs::path out = args.get("out", (fs::path(manifest.folder) / "ablation").string());
  std::vector<std::string> pass;
  if (args.has("config")) pass.insert(pass.end(), {"--config", args.get("config", "")});
  for (const std::string& s : args.all("set")) pass.insert(pass.end(), {"--set", s});
  const Parameters parameters = load_parameters(args);
  const CaseReference reference = read_case_reference(manifest, parameters);

  std::vector<Variant> variants = {{"footprint+dura", "biomechanical", {"constraints.vessel_rows=0"}},
                                   {"vessels+dura", "biomechanical", {"constraints.probe_rows=0"}},
                                   {"all", "biomechanical", {}},
                                   {"rigid", "rigid", {}}};
  if (reference.us_view && !reference.truth.vessel_tree_after.points_ras_mm.empty()) {
    variants.push_back({"true-vessels", "biomechanical", {}, Variant::UsVessels::kTrueInView});
    variants.push_back({"shown-vessels", "biomechanical", {}, Variant::UsVessels::kTrueShown});
  }
  nlohmann::json all = nlohmann::json::array();
  std::FILE* const text = args.has("json") ? stderr : stdout;
  std::fprintf(text, "ablation on %s\n", manifest.case_id.c_str());
  std::fprintf(text, "  %-15s %-10s %5s %5s %5s  %-22s %-22s %-22s %9s %s\n", "variant", "status", "beta", "Phi", "dura",
               "vessel mm (corrected)", "vessels in view mm", "tumor mm (corrected)", "structure", "field mm");
  for (const Variant& v : variants) {
    const fs::path dir = out / v.name;
    fs::remove_all(dir);
    std::vector<std::string> reg = {"--case", manifest.folder, "--out", dir.string(), "--method", v.method,
                                    "--accept-unconverged"};
    if (v.us_vessels == Variant::UsVessels::kTrueInView)
      reg.insert(reg.end(), {"--us-vessels", write_true_vessels_in_view(reference, dir).string()});
    if (v.us_vessels == Variant::UsVessels::kTrueShown) {
      const ScalarVolume doppler = read_scalar_volume(manifest.path("doppler"));
      reg.insert(reg.end(), {"--us-vessels", write_true_vessels_shown(reference, doppler, dir).string()});
    }
    reg.insert(reg.end(), pass.begin(), pass.end());
    for (const std::string& o : v.overrides) reg.insert(reg.end(), {"--set", o});
    run_register(Arguments(reg));
    const RegistrationOutput output = read_registration_output(dir);
    const nlohmann::json& registration = output.provenance["registration"];
    const std::string status = v.method == "rigid" ? "rigid" : registration.value("status", "?");
    const auto rows = [&](const char* kind) {
      return registration.contains("constraints") && registration["constraints"].contains(kind)
                 ? registration["constraints"][kind].value("rows", 0)
                 : 0;
    };
    const int beta = rows("beta_probe_unilateral"), phi = rows("phi_vessel_bounded"),
              dura = rows("omega_dura_bilateral") + rows("psi_dura_unilateral");
    const CaseScore s = score_case(reference, output.field_mm);
    char vessel[64], view[64] = "-", tumor[64], field[64] = "-";
    std::snprintf(vessel, sizeof vessel, "%.2f (%.1f%%)", s.landmarks.vessel.after.mean_mm,
                  s.landmarks.vessel.percent_shift_corrected);
    std::snprintf(tumor, sizeof tumor, "%.2f (%.1f%%)", s.landmarks.tumor.after.mean_mm,
                  s.landmarks.tumor.percent_shift_corrected);
    if (const auto& w = s.vessel_tree_in_view)
      std::snprintf(view, sizeof view, "%.2f (%.1f%%)", w->after.mean_mm, w->percent_shift_corrected);
    if (s.dense) std::snprintf(field, sizeof field, "%.2f", s.dense->after_mean_mm);
    std::fprintf(text, "  %-15s %-10s %5d %5d %5d  %-22s %-22s %-22s %9.2f %s\n", v.name.c_str(), status.c_str(), beta,
                 phi, dura, vessel, view, tumor, s.landmarks.structure_after.stats.mean_mm, field);
    nlohmann::json j = score_json(s);
    j["variant"] = v.name;
    j["status"] = status;
    j["beta_rows"] = beta;
    j["phi_rows"] = phi;
    j["dura_rows"] = dura;
    all.push_back(j);
  }
  std::fprintf(text, "  before: vessel %.2f mm, tumor %.2f mm", all[0]["vessel_before_mm"].get<double>(),
               all[0]["tumor_before_mm"].get<double>());
  if (all[0].contains("vessel_view_before_mm")) {
    std::fprintf(text, ", vessel tree in view %.2f mm (%d nodes)", all[0]["vessel_view_before_mm"].get<double>(),
                 all[0]["vessel_view_nodes"].get<int>());
  }
  std::fprintf(text, "\n");
  if (args.has("json")) std::printf("%s\n", all.dump(2).c_str());
  return 0;
}

}  // namespace brainshift::cli
