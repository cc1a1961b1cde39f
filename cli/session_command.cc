#include "cli/session_command.h"

#include "imaging/image_io.h"
#include "preop/case_manifest.h"
#include "server/session_builder.h"

#include <spdlog/spdlog.h>

namespace brainshift::cli {

const char* const kSessionHelp = R"(brainshift session - write a console session recording for a case folder

Usage:
  brainshift session --case DIR --out FILE

Reads the case's MRI, labels, MRA, Doppler and B-mode volumes (case.json roles mri, labels,
mra, doppler, bmode) and writes the messages a navigation console would send: SelectCase,
the three preop IMAGEs, BuildModel, then US_DOPPLER and US_BMODE (the pair starts the
registration). Deterministic: the same case gives the same bytes. Play it with
`brainshift replay FILE --to HOST:PORT` or `--offline`.
)";

int run_session(const Arguments& args) {
  args.check_known({"case", "out", "config", "set"});
  if (!args.has("case") || !args.has("out")) throw std::invalid_argument("session needs --case DIR and --out FILE");
  const CaseManifest manifest = read_case_manifest(args.get("case", ""));
  server::SessionSpec spec;
  spec.case_id = manifest.case_id;
  spec.mri = read_scalar_volume(manifest.path("mri"));
  spec.labels = read_label_volume(manifest.path("labels"));
  spec.mra = read_scalar_volume(manifest.path("mra"));
  spec.acquisitions.emplace_back(read_scalar_volume(manifest.path("doppler")), read_scalar_volume(manifest.path("bmode")));
  server::write_session_recording(args.get("out", ""), spec);
  spdlog::info("session of case {} written to {}", spec.case_id, args.get("out", ""));
  return 0;
}

}  // namespace brainshift::cli
