#include "cli/build_model_command.h"

#include "imaging/image_io.h"
#include "preop/case_manifest.h"
#include "preop/model_builder.h"
#include "preop/model_export.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace brainshift::cli {

const char* const kBuildModelHelp = R"(brainshift build-model - build a patient model bundle before surgery (paper §5.1)

Usage:
  brainshift build-model --case DIR [--out BUNDLE] [options]
  brainshift build-model --mri FILE --labels FILE --mra FILE --out BUNDLE [options]

Reads the preop MRI, label volume and MRA (NIfTI, NRRD or MetaImage; MRI and labels on one grid),
meshes the tumor hemisphere with CGAL, builds the collision/dura surface, chooses the
boundary conditions, extracts the MRA vessel skeleton around the tumor, precomputes the
compliance, and writes one model bundle (atomically). Each stage's time and summary are
logged as it ends; a build report (JSON) is written beside the bundle as BUNDLE.json.
Label numbers, mesh sizes and the other model.* keys come from the config.

Options:
  --case DIR        case folder with a case.json manifest (roles mri, labels, mra);
                    the bundle defaults to DIR/model.bsm
  --mri, --labels, --mra FILE   the three volumes, instead of --case
  --out BUNDLE      the bundle file to write
  --case-id ID      recorded in the bundle (default: the manifest's, else "case")
  --export DIR      also write mesh.vtu, surface.vtp (BC per vertex), vessels.vtp
  --json            print the build report as JSON on stdout
  --config FILE     parameter file (default config/brainshift.yaml)
  --set KEY=VALUE   override one parameter, e.g. --set model.cell_size_mm=4 (repeatable)
)";

int run_build_model(const Arguments& args) {
  args.check_known({"case", "mri", "labels", "mra", "out", "case-id", "export", "json", "config", "set"});
  const Parameters parameters = load_parameters(args);
  std::map<std::string, std::string> paths;
  std::string case_id = args.get("case-id", "case");
  std::string out = args.get("out", "");
  if (args.has("case")) {
    const CaseManifest manifest = read_case_manifest(args.get("case", ""));
    for (const char* role : {"mri", "labels", "mra"}) paths[role] = manifest.path(role);
    if (!args.has("case-id")) case_id = manifest.case_id;
    if (out.empty()) out = (std::filesystem::path(manifest.folder) / "model.bsm").string();
  } else {
    for (const char* role : {"mri", "labels", "mra"}) {
      if (!args.has(role)) throw std::invalid_argument(std::string("missing --") + role + " (or give --case DIR)");
      paths[role] = args.get(role, "");
    }
  }
  if (out.empty()) throw std::invalid_argument("missing --out BUNDLE");

  PreopImages images;
  images.mri = read_scalar_volume(paths["mri"]);
  images.labels = read_label_volume(paths["labels"]);
  images.mra = read_scalar_volume(paths["mra"]);
  spdlog::info("read MRI {}, labels {}, MRA {}", paths["mri"], paths["labels"], paths["mra"]);

  BuildReport report;
  ModelBundle bundle = build_model(images, parameters, case_id, &report, [](const BuildStage& stage) {
    spdlog::info("{:<10} {:7.2f} s  {}", stage.name, stage.seconds, stage.summary);
  });
  for (const auto& [role, path] : paths) bundle.input_sha256[role] = file_sha256(path);
  const std::string sha = save_model_bundle(out, bundle);
  spdlog::info("model bundle {} ({:.1f} MB, sha256 {}), total {:.2f} s", out,
               std::filesystem::file_size(out) / 1e6, sha, report.total_seconds);

  nlohmann::json json = {{"bundle", out}, {"sha256", sha}, {"case_id", case_id}, {"total_seconds", report.total_seconds}};
  for (const BuildStage& s : report.stages) json["stages"].push_back({{"name", s.name}, {"seconds", s.seconds}, {"summary", s.summary}});
  const MeshQuality& q = report.mesh_quality;
  json["mesh"] = {{"nodes", q.nodes}, {"tets", q.tets}, {"min_dihedral_deg", q.min_dihedral_deg},
                  {"max_dihedral_deg", q.max_dihedral_deg}, {"min_radius_ratio", q.min_radius_ratio},
                  {"mean_radius_ratio", q.mean_radius_ratio}, {"mean_edge_mm", q.mean_edge_mm},
                  {"removed_tets", report.removed_tets},     {"gate_passed", report.mesh_gate.passed},
                  {"gate", to_string(report.mesh_gate)},      {"mesh_seed", report.mesh_seed},
                  {"meshings", report.mesh_attempts}};
  json["inputs_sha256"] = bundle.input_sha256;
  std::ofstream(out + ".json") << json.dump(2) << "\n";
  if (args.has("export")) {
    export_model_files(bundle, args.get("export", ""));
    spdlog::info("model parts written to {}", args.get("export", ""));
  }
  if (args.has("json")) std::printf("%s\n", json.dump(2).c_str());
  return 0;
}

}  // namespace brainshift::cli
