#include "cli/session_command.h"

#include "imaging/image_io.h"
#include "preop/case_manifest.h"
#include "reconstruction/plus_sequence.h"
#include "server/session_builder.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

namespace brainshift::cli {

const char* const kSessionHelp = R"(brainshift session - write a console session recording for a case folder

Usage:
  brainshift session --case DIR --out FILE [--sweep 3d|2d]

Reads the case's MRI, labels and MRA (case.json roles mri, labels, mra) and writes the
messages a navigation console would send: SelectCase, the three preop IMAGEs, BuildModel,
then the acquisition:
  --sweep 3d (default)  the reconstructed volumes (roles doppler, bmode): US_DOPPLER and
                        US_BMODE, the pair starts the registration;
  --sweep 2d            the freehand sweep of tracked 2D frames (roles sweep_bmode and
                        sweep_doppler, PLUS sequence files, and case.json's "sweep":
                        image_to_probe, reference_to_ras, the per-frame transform), streamed
                        as PlusServer would: TRANSFORM ReferenceToRas, StartAcquisition, per
                        frame a ProbeToReference TRANSFORM and the two frames, StopAcquisition
                        (server/session_builder.h; `brainshift phantom --sweep 2d` writes
                        such a case).
Deterministic: the same case gives the same bytes. Play it with `brainshift replay FILE
--to HOST:PORT` or `--offline`.
)";

namespace {

Matrix4Rows matrix_of(const nlohmann::json& value, const std::string& key, const std::string& folder) {
  if (!value.contains(key) || !value[key].is_array() || value[key].size() != 16) {
    throw std::invalid_argument("case " + folder + ": case.json \"sweep\" needs \"" + key + "\", 16 numbers");
  }
  Matrix4Rows m{};
  for (std::size_t i = 0; i < 16; ++i) m[i] = value[key][i].get<double>();
  return m;
}

server::SweepStream read_sweep(const CaseManifest& manifest) {
  const nlohmann::json root = nlohmann::json::parse(manifest.text);
  if (!root.contains("sweep")) {
    throw std::invalid_argument("case " + manifest.folder + " has no \"sweep\" in case.json (make it with phantom --sweep 2d)");
  }
  const nlohmann::json& sweep = root["sweep"];
  PlusSequenceOptions options;
  options.transform = sweep.value("transform", "ProbeToReference");
  server::SweepStream stream;
  stream.bmode = read_plus_sequence(manifest.path("sweep_bmode"), options).frames;
  stream.doppler = read_plus_sequence(manifest.path("sweep_doppler"), options).frames;
  stream.image_to_probe = matrix_of(sweep, "image_to_probe", manifest.folder);
  stream.reference_to_ras = matrix_of(sweep, "reference_to_ras", manifest.folder);
  return stream;
}

}  // namespace

int run_session(const Arguments& args) {
  args.check_known({"case", "out", "sweep", "config", "set"});
  if (!args.has("case") || !args.has("out")) throw std::invalid_argument("session needs --case DIR and --out FILE");
  const std::string sweep = args.get("sweep", "3d");
  if (sweep != "3d" && sweep != "2d") throw std::invalid_argument("--sweep " + sweep + " is not 3d or 2d");
  const CaseManifest manifest = read_case_manifest(args.get("case", ""));
  server::SessionSpec spec;
  spec.case_id = manifest.case_id;
  spec.mri = read_scalar_volume(manifest.path("mri"));
  spec.labels = read_label_volume(manifest.path("labels"));
  spec.mra = read_scalar_volume(manifest.path("mra"));
  if (sweep == "3d") {
    spec.acquisitions.emplace_back(read_scalar_volume(manifest.path("doppler")), read_scalar_volume(manifest.path("bmode")));
  } else {
    spec.sweep = read_sweep(manifest);
  }
  server::write_session_recording(args.get("out", ""), spec);
  spdlog::info("session of case {} written to {}", spec.case_id, args.get("out", ""));
  return 0;
}

}  // namespace brainshift::cli
