#include "cli/session_command.h"

#include "imaging/image_io.h"
#include "preop/case_manifest.h"
#include "reconstruction/plus_sequence.h"
#include "server/session_builder.h"

#include <spdlog/spdlog.h>

#include <cmath>

namespace brainshift::cli {

const char* const kSessionHelp = R"(brainshift session - write a console session recording for a case folder

Usage:
  brainshift session --case DIR --out FILE [--sweep 3d|2d] [--tracker-offset-s S]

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
                        such a case). --tracker-offset-s S stamps every pose S s after
                        its frames, a tracker clock ahead of the video's (the daemon's
                        reconstruction.time_offset_s undoes it); default 0.
Deterministic: the same case gives the same bytes. Play it with `brainshift replay FILE
--to HOST:PORT` or `--offline`.
)";

namespace {

server::SweepStream read_sweep(const CaseManifest& manifest) {
  const CaseSweep sweep = read_case_sweep(manifest);
  PlusSequenceOptions options;
  options.transform = sweep.transform;
  server::SweepStream stream;
  stream.bmode = read_plus_sequence(sweep.bmode_path, options).frames;
  options.channel = FrameChannel::kDoppler;
  stream.doppler = read_plus_sequence(sweep.doppler_path, options).frames;
  stream.image_to_probe = sweep.image_to_probe;
  stream.reference_to_ras = sweep.reference_to_ras;
  return stream;
}

}  // namespace

int run_session(const Arguments& args) {
  args.check_known({"case", "out", "sweep", "tracker-offset-s", "config", "set"});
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
    if (args.has("tracker-offset-s")) throw std::invalid_argument("--tracker-offset-s goes with --sweep 2d");
    spec.acquisitions.emplace_back(read_scalar_volume(manifest.path("doppler")), read_scalar_volume(manifest.path("bmode")));
  } else {
    spec.sweep = read_sweep(manifest);
    spec.sweep->tracker_offset_s = args.get_double("tracker-offset-s", 0);
    if (!(std::abs(spec.sweep->tracker_offset_s) <= 2)) {
      throw std::invalid_argument("--tracker-offset-s " + args.get("tracker-offset-s", "") + " is outside [-2, 2] s");
    }
  }
  server::write_session_recording(args.get("out", ""), spec);
  spdlog::info("session of case {} written to {}", spec.case_id, args.get("out", ""));
  return 0;
}

}  // namespace brainshift::cli
