#include "cli/evaluate_command.h"

#include "imaging/image_io.h"
#include "cli/build_model_command.h"
#include "cli/case_scoring.h"
#include "cli/phantom_command.h"
#include "cli/register_command.h"
#include "intraop/ground_truth.h"
#include "preop/phantom/skeleton_noise.h"
#include "intraop/markups_io.h"
#include "preop/case_manifest.h"
#include "protocol/frame_reader.h"
#include "protocol/image_codec.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <optional>
#include <cstring>
#include <unistd.h>
#include <iterator>
#include <span>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace brainshift::cli {

const char* const kEvaluateHelp = R"(brainshift evaluate - score brain-shift corrections against ground truth

Usage:
  brainshift evaluate --case DIR [--field FILE] [--rigid-field FILE] [--json]
  brainshift evaluate --before FILE --after FILE --field FILE [--json]
  brainshift evaluate --phantom colin27|ellipsoid --seed S [--site SITE] [--removed PCT]
                      [--added PCT] [--keep DIR] [--json]

With --case (a phantom folder or any case whose case.json has the roles landmarks and
optionally vessel_tree), scores the forward displacement field FILE (default
DIR/registration/displacement_field.nii) and the rigid baseline's (default
DIR/registration-rigid/displacement_field.nii, when present; a field may also be an
OpenIGTLink IMAGE file, e.g. DISPLACEMENT.igtl from a replay) on the vessel landmarks
(Table 5), the tumor landmarks (Table 1) and the anatomical structure (Table 6: closest
point with unique pairing, % associated). With a vessel_tree that has points_before and a
bmode, also on the true tree's nodes in the US view (those whose intraop position lies in
the B-mode's swept region), scored as landmarks: the vessel landmarks are bifurcations
near the craniotomy, many outside the US volume. Any tool's field works (e.g. elastix's
deformationField.nii); it must be the forward field u (x -> x + u(x)).
With --before/--after, two 3D Slicer markups point lists (.mrk.json or .fcsv) paired by
label score the field on those landmarks.
With --phantom, runs the whole chain in a temporary folder (kept with --keep DIR):
phantom case, model bundle, the biomechanical and the rigid registrations, evaluation.
With --removed/--added, the paper's skeleton noise model (§7.2.2: +-0.5 mm perturbation,
PCT % of the nodes removed with their 1st-5th level neighbours, PCT % added as spurious
vessels) applied to the phantom's true deformed vessel tree inside the US sweep replaces
the Doppler extraction (seeded by --seed).
% of shift corrected = 100 (1 - mean after / mean before).

When the case has a true_displacement field (a phantom), the field is also scored densely
against it over the brain and tumor voxels: before |u_true|, after |u_true - u| (mean,
p95, max); the true field is read in the component frame its case.json entry states.
With --us-doppler FILE --us-bmode FILE (e.g. volumes reconstructed from a 2D sweep by
`brainshift reconstruct`, or the case's own), the US volumes are scored too: the vessels
the product's extraction finds in them against the true deformed tree inside their swept
region (recall and precision at 1.5 mm, as validate's skeleton check).

Options:
  --field-components LPS|RAS  the frame of the vector components of --field and
                    --rigid-field (default: what the provenance.json beside the field states,
                    else LPS, as ITK, 3D Slicer and elastix write them)
  --us-doppler FILE, --us-bmode FILE   US volumes to score (see above; JSON key us_vessels)
  --json            print one JSON object (keys vessel_before_mm, vessel_after_mm,
                    vessel_rigid_mm, vessel_view_*, tumor_*, structure_*, field_*: means, mm;
                    *_corrected_percent)
)";

namespace {

// The component frame of a field file: --field-components when given, else what the
// provenance.json beside it states for that file (a `register` output folder), else LPS,
// the convention of ITK, 3D Slicer and elastix (imaging/image_io.h).
ComponentFrame field_components(const Arguments& args, const std::string& path) {
  if (args.has("field-components")) return parse_component_frame(args.get("field-components", ""), "--field-components");
  const std::filesystem::path file(path);
  const auto provenance = file.parent_path() / "provenance.json";
  if (std::filesystem::exists(provenance)) {
    std::ifstream in(provenance);
    const nlohmann::json p = nlohmann::json::parse(in, nullptr, false);
    const std::string name = file.filename().string();
    if (p.is_object() && p.contains("component_frames") && p["component_frames"].is_object() &&
        p["component_frames"].contains(name) && p["component_frames"][name].is_string()) {
      return parse_component_frame(p["component_frames"][name].get<std::string>(), provenance.string());
    }
  }
  return ComponentFrame::kLps;
}

// A displacement field file: any volume format image_io reads, its components in the
// frame `components`, or an OpenIGTLink IMAGE message as the daemon sent it
// (DISPLACEMENT.igtl in a replay's output: RAS components, its ComponentFrame metadata).
VectorVolume read_field(const std::string& path, ComponentFrame components) {
  if (std::filesystem::path(path).extension() != ".igtl") return read_vector_volume(path, components);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open field '" + path + "'");
  std::vector<char> bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  protocol::FrameReader reader;
  reader.feed(std::as_bytes(std::span<const char>(bytes)));
  const auto frame = reader.take_frame();
  if (!frame) throw std::runtime_error("field '" + path + "' holds no complete OpenIGTLink message");
  const protocol::ImageVolume image = protocol::decode_image(*frame);
  if (image.components != 3 || image.scalar_type != protocol::ScalarType::kFloat32)
    throw std::runtime_error("field '" + path + "' is not a 3-component float32 IMAGE");
  VectorVolume v = make_volume<std::array<float, 3>>(image.dims_ijk, image.X_ras_ijk, {0.0f, 0.0f, 0.0f});
  std::memcpy(v.voxels.data(), image.voxels.data(), image.voxels.size());
  return v;
}

nlohmann::json stats_json(const DistanceStats& s) {
  return {{"count", s.count}, {"mean_mm", s.mean_mm}, {"sd_mm", s.sd_mm}, {"max_mm", s.max_mm}};
}

std::string table_cell(const DistanceStats& s) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(2);
  o << s.mean_mm << " +- " << s.sd_mm << " (" << s.max_mm << ")";
  return o.str();
}

std::string structure_cell(const StructurePairing& p) {
  std::ostringstream o;
  o.setf(std::ios::fixed);
  o.precision(2);
  o << p.stats.mean_mm << " mm, " << p.percent_associated << "% associated";
  return o.str();
}


// The phantom's true deformed tree inside the B-mode sweep (voxels > 0), with the §7.2.2 noise.
std::string write_noisy_vessels(const CaseManifest& manifest, double removed, double added, std::uint64_t seed) {
  CaseTruth truth;
  read_vessel_tree_json(manifest.path("vessel_tree"), &truth);
  const SkeletonGraph seen = tree_inside_volume(truth.vessel_tree_after, read_scalar_volume(manifest.path("bmode")));
  SkeletonNoiseOptions noise;
  noise.removed_percent = removed;
  noise.added_percent = added;
  SkeletonNoiseReport report;
  const SkeletonGraph noisy = add_skeleton_noise(seen, noise, seed, &report);
  spdlog::info("noise model: {} true vessel nodes in the sweep, {} removed, {} added ({} spurious vessels)",
               report.input_nodes, report.removed_nodes, report.added_nodes, report.spurious_vessels);
  const std::string path = (std::filesystem::path(manifest.folder) / "noisy_vessels.json").string();
  write_vessel_tree_json(noisy, path);
  return path;
}

std::vector<std::string> passthrough(const Arguments& args) {
  std::vector<std::string> v;
  if (args.has("config")) v.insert(v.end(), {"--config", args.get("config", "")});
  for (const std::string& s : args.all("set")) v.insert(v.end(), {"--set", s});
  return v;
}

int run_phantom_chain(const Arguments& args) {
  const std::string kind = args.get("phantom", "");
  const std::string seed = args.get("seed", "1");
  const std::filesystem::path dir =
      args.has("keep") ? std::filesystem::path(args.get("keep", ""))
                       : std::filesystem::temp_directory_path() /
                             ("brainshift-evaluate-" + kind + "-" + seed + "-" + std::to_string(::getpid()));
  std::vector<std::string> phantom = {kind, "--seed", seed, "--out", dir.string()};
  if (args.has("site")) phantom.insert(phantom.end(), {"--site", args.get("site", "")});
  run_phantom(Arguments(phantom));
  std::vector<std::string> build = {"--case", dir.string()};
  const auto extra = passthrough(args);
  build.insert(build.end(), extra.begin(), extra.end());
  run_build_model(Arguments(build));
  std::vector<std::string> reg = build;
  if (args.has("removed") || args.has("added")) {
    const CaseManifest manifest = read_case_manifest(dir.string());
    reg.insert(reg.end(), {"--us-vessels", write_noisy_vessels(manifest, args.get_double("removed", 0),
                                                               args.get_double("added", 0), std::stoull(seed))});
  }
  // Evaluated whatever the solve's status (it is in provenance.json and printed below).
  std::vector<std::string> biomechanical = reg;
  biomechanical.push_back("--accept-unconverged");
  const bool unconverged = run_register(Arguments(biomechanical)) == kExitUnconverged;
  reg.insert(reg.end(), {"--method", "rigid"});
  run_register(Arguments(reg));
  std::vector<std::string> eval = {"--case", dir.string()};
  if (args.has("json")) eval.push_back("--json");
  const int rc = run_evaluate(Arguments(eval));
  if (unconverged) spdlog::warn("the biomechanical solve did not converge: its figures are not an equilibrium's");
  if (!args.has("keep")) std::filesystem::remove_all(dir);
  return rc;
}

}  // namespace

int run_evaluate(const Arguments& args) {
  args.check_known({"case", "field", "rigid-field", "field-components", "before", "after", "phantom", "seed", "site",
                    "removed", "added", "keep", "json", "config", "set", "us-doppler", "us-bmode"});
  if (args.has("phantom")) return run_phantom_chain(args);
  nlohmann::json j;
  std::FILE* const out = args.has("json") ? stderr : stdout;  // --json: stdout holds the JSON only
  if (args.has("before") || args.has("after")) {
    if (!args.has("before") || !args.has("after") || !args.has("field"))
      throw std::invalid_argument("--before, --after and --field go together");
    const LabelPairs pairs = pair_by_label(read_markups(args.get("before", "")), read_markups(args.get("after", "")));
    if (pairs.labels.empty()) throw std::invalid_argument("the two markups lists share no label");
    const VectorVolume field = read_field(args.get("field", ""), field_components(args, args.get("field", "")));
    const LandmarkComparison c =
        compare_landmarks(pairs.first_ras_mm, pairs.second_ras_mm, map_points(pairs.first_ras_mm, field));
    std::fprintf(out, "%zu landmark pairs: before %s mm, after %s mm, %.1f%% of the shift corrected\n", pairs.labels.size(),
                table_cell(c.before).c_str(), table_cell(c.after).c_str(), c.percent_shift_corrected);
    j = {{"landmarks", pairs.labels.size()}, {"before", stats_json(c.before)}, {"after", stats_json(c.after)},
         {"corrected_percent", c.percent_shift_corrected}, {"landmark_before_mm", c.before.mean_mm},
         {"landmark_after_mm", c.after.mean_mm}};
    if (args.has("json")) std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  if (!args.has("case")) throw std::invalid_argument("give --case DIR, or --before/--after/--field");
  const CaseManifest manifest = read_case_manifest(args.get("case", ""));
  const std::filesystem::path folder(manifest.folder);
  const std::string field_path = args.get("field", (folder / "registration" / "displacement_field.nii").string());
  std::string rigid_path = args.get("rigid-field", (folder / "registration-rigid" / "displacement_field.nii").string());
  if (!args.has("rigid-field") && !std::filesystem::exists(rigid_path)) rigid_path.clear();
  // The truth is read (the true field in the frame its manifest states) before anything is printed.
  const CaseReference reference = read_case_reference(manifest, load_parameters(args));
  const VectorVolume our_field = read_field(field_path, field_components(args, field_path));
  const CaseScore our_score = score_case(reference, our_field);
  const FieldScore& ours = our_score.landmarks;
  const std::optional<DenseFieldScore>& dense = our_score.dense;
  j["case_id"] = manifest.case_id;
  j["field"] = field_path;
  j["vessel_before_mm"] = ours.vessel.before.mean_mm;
  j["vessel_after_mm"] = ours.vessel.after.mean_mm;
  j["vessel_corrected_percent"] = ours.vessel.percent_shift_corrected;
  j["tumor_before_mm"] = ours.tumor.before.mean_mm;
  j["tumor_after_mm"] = ours.tumor.after.mean_mm;
  j["tumor_corrected_percent"] = ours.tumor.percent_shift_corrected;
  j["structure_before_mm"] = ours.structure_before.stats.mean_mm;
  j["structure_after_mm"] = ours.structure_after.stats.mean_mm;
  j["structure_before_associated_percent"] = ours.structure_before.percent_associated;
  j["structure_after_associated_percent"] = ours.structure_after.percent_associated;
  j["vessel"] = {{"before", stats_json(ours.vessel.before)}, {"after", stats_json(ours.vessel.after)},
                 {"best_rigid_fit", stats_json(ours.vessel.best_rigid_residual)}};
  j["tumor"] = {{"before", stats_json(ours.tumor.before)}, {"after", stats_json(ours.tumor.after)},
                {"best_rigid_fit", stats_json(ours.tumor.best_rigid_residual)}};
  std::fprintf(out, "case %s (%s)\n", manifest.case_id.c_str(), field_path.c_str());
  std::fprintf(out, "  vessel landmarks (Table 5)  before %s  after %s mm  corrected %.1f%%\n",
              table_cell(ours.vessel.before).c_str(), table_cell(ours.vessel.after).c_str(),
              ours.vessel.percent_shift_corrected);
  if (const auto& v = our_score.vessel_tree_in_view) {
    j["vessel_view_nodes"] = v->before.count;
    j["vessel_view_before_mm"] = v->before.mean_mm;
    j["vessel_view_after_mm"] = v->after.mean_mm;
    j["vessel_view_corrected_percent"] = v->percent_shift_corrected;
    std::fprintf(out, "  vessel tree in US view (%d nodes)  before %s  after %s mm  corrected %.1f%%\n", v->before.count,
                 table_cell(v->before).c_str(), table_cell(v->after).c_str(), v->percent_shift_corrected);
  }
  std::fprintf(out, "  tumor landmarks  (Table 1)  before %s  after %s mm  corrected %.1f%%\n",
              table_cell(ours.tumor.before).c_str(), table_cell(ours.tumor.after).c_str(),
              ours.tumor.percent_shift_corrected);
  std::fprintf(out, "  structure        (Table 6)  before %s  after %s\n", structure_cell(ours.structure_before).c_str(),
              structure_cell(ours.structure_after).c_str());
  if (dense) {
    j["field_voxels"] = dense->voxels;
    j["field_voxels_outside"] = dense->outside_field;
    j["field_before_mm"] = dense->before_mean_mm;
    j["field_after_mm"] = dense->after_mean_mm;
    j["field_after_p95_mm"] = dense->after_p95_mm;
    j["field_after_max_mm"] = dense->after_max_mm;
    std::fprintf(out, "  field vs true field, %d brain voxels%s  before %.2f  after %.2f mm (p95 %.2f, max %.2f)\n",
                 dense->voxels, dense->outside_field ? (" (" + std::to_string(dense->outside_field) + " outside the field)").c_str() : "",
                 dense->before_mean_mm, dense->after_mean_mm, dense->after_p95_mm, dense->after_max_mm);
  }
  if (!rigid_path.empty()) {
    const CaseScore rigid_score = score_case(reference, read_field(rigid_path, field_components(args, rigid_path)));
    const FieldScore& rigid = rigid_score.landmarks;
    j["rigid_field"] = rigid_path;
    j["vessel_rigid_mm"] = rigid.vessel.after.mean_mm;
    j["vessel_rigid_corrected_percent"] = rigid.vessel.percent_shift_corrected;
    j["tumor_rigid_mm"] = rigid.tumor.after.mean_mm;
    j["tumor_rigid_corrected_percent"] = rigid.tumor.percent_shift_corrected;
    j["structure_rigid_mm"] = rigid.structure_after.stats.mean_mm;
    std::string rigid_view;
    if (const auto& v = rigid_score.vessel_tree_in_view) {
      j["vessel_view_rigid_mm"] = v->after.mean_mm;
      j["vessel_view_rigid_corrected_percent"] = v->percent_shift_corrected;
      char text[96];
      std::snprintf(text, sizeof text, ", vessel tree in view %.2f mm (%.1f%%)", v->after.mean_mm, v->percent_shift_corrected);
      rigid_view = text;
    }
    j["structure_rigid_associated_percent"] = rigid.structure_after.percent_associated;
    std::string rigid_dense;
    if (rigid_score.dense) {
      const DenseFieldScore& d = *rigid_score.dense;
      j["field_rigid_after_mm"] = d.after_mean_mm;
      j["field_rigid_after_p95_mm"] = d.after_p95_mm;
      std::ostringstream o;
      o.setf(std::ios::fixed);
      o.precision(2);
      o << ", field " << d.after_mean_mm << " mm (p95 " << d.after_p95_mm << ")";
      rigid_dense = o.str();
    }
    std::fprintf(out, "  rigid baseline (%s)\n", rigid_path.c_str());
    std::fprintf(out, "    vessel %s mm (%.1f%%)%s, tumor %s mm (%.1f%%), structure %s%s\n", table_cell(rigid.vessel.after).c_str(),
                rigid.vessel.percent_shift_corrected, rigid_view.c_str(), table_cell(rigid.tumor.after).c_str(),
                rigid.tumor.percent_shift_corrected, structure_cell(rigid.structure_after).c_str(), rigid_dense.c_str());
  }
  if (args.has("us-doppler") || args.has("us-bmode")) {
    if (!args.has("us-doppler") || !args.has("us-bmode")) throw std::invalid_argument("--us-doppler and --us-bmode go together");
    const SkeletonMatch m = score_us_vessels(manifest, read_scalar_volume(args.get("us-doppler", "")),
                                             read_scalar_volume(args.get("us-bmode", "")), load_parameters(args));
    j["us_vessels"] = {{"doppler", args.get("us-doppler", "")},
                       {"true_length_mm", m.true_length_mm},
                       {"extracted_length_mm", m.extracted_length_mm},
                       {"recall", m.recall},
                       {"precision", m.precision}};
    std::fprintf(out, "  US vessels extracted from %s: %.0f mm of the true deformed tree in the sweep, recall %.1f%%, "
                 "precision %.1f%% at %.1f mm\n",
                 args.get("us-doppler", "").c_str(), m.true_length_mm, 100 * m.recall, 100 * m.precision, kSkeletonToleranceMm);
  }
  const auto provenance = std::filesystem::path(field_path).parent_path() / "provenance.json";
  if (std::filesystem::exists(provenance)) {
    std::ifstream in(provenance);
    const nlohmann::json p = nlohmann::json::parse(in, nullptr, false);
    if (p.is_object() && p.contains("intraop_seconds")) j["intraop_seconds"] = p["intraop_seconds"];
  }
  if (args.has("json")) std::printf("%s\n", j.dump(2).c_str());
  return 0;
}

}  // namespace brainshift::cli
