#include "cli/reconstruct_command.h"

#include "imaging/image_io.h"
#include "preop/case_manifest.h"
#include "reconstruction/plus_sequence.h"
#include "reconstruction/volume_reconstruction.h"
#include "server/wire_volumes.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace brainshift::cli {

const char* const kReconstructHelp = R"(brainshift reconstruct - US volumes from a freehand sweep of tracked 2D frames (PLUS sequence files)

Usage:
  brainshift reconstruct --sequence FILE [--doppler-sequence FILE] --out DIR [options]
  brainshift reconstruct --case DIR --out DIR [options]

Reads a PLUS sequence file (MetaImage .seq.mha / .igs.mha or NRRD .seq.nrrd / .igs.nrrd:
8-bit frames with a pose per frame; RGB frames (both containers) are mapped to one intensity, the
B-mode by its luminance, the colour Doppler by its chroma max - min, reconstruction/
frame_intensity.h) and reconstructs the frames onto a grid aligned with the
sweep, by pixel nearest neighbour with compounding and hole filling (Gobbi and Peters 2002,
as PLUS): the B-mode by the mean of the frames, the Doppler (grey-level power Doppler, one
intensity a pixel) by their maximum, on the B-mode sweep's grid. Frames with an invalid pose
or image, duplicates and frames out of time order are skipped and counted. Writes
DIR/us_bmode.nii.gz, DIR/us_doppler.nii.gz (with --doppler-sequence) and
DIR/reconstruction.json (frames used and skipped, grid, timings), in RAS: what `register
--doppler --bmode` reads (0 outside the swept region).

With --case, the case's sweep (case.json roles sweep_bmode and sweep_doppler and its
"sweep": transform, image_to_probe, reference_to_ras; `brainshift phantom --sweep 2d`
writes such a case); the flags below override its entries.

Options:
  --case DIR                a case folder with a sweep
  --sequence FILE           the B-mode frames
  --doppler-sequence FILE   the power-Doppler frames of the same sweep (their own poses)
  --out DIR                 output folder (created)
  --transform NAME          the per-frame transform (default ImageToReference); a ProbeTo...
                            transform is composed with --image-to-probe
  --image-to-probe "M"      the ImageToProbe calibration, 16 numbers (4x4 row-major, mm per
                            pixel in its first two columns); default identity
  --reference-to-ras "M"    ReferenceToRas, the navigation system's patient registration, 16
                            numbers; default identity
  --spacing-mm S            voxel size of the output grid (default: reconstruction.spacing_mm, 0.5)
  --hole-fill-radius R      hole-filling kernel half-width in voxels (default 1; 0: none)
  --min-frames N            fewer usable frames is an error (default 10)
  --min-sweep-mm L          a sweep whose frame centres span less is an error (default 5)
  --config FILE, --set reconstruction.KEY=VALUE   the defaults of the four above
)";

namespace {

Matrix4Rows matrix_argument(const Arguments& args, const std::string& flag, const Matrix4Rows& otherwise) {
  if (!args.has(flag)) return otherwise;
  std::istringstream in(args.get(flag, ""));
  Matrix4Rows m{};
  int count = 0;
  for (double value = 0; in >> value; ++count) {
    if (count < 16) m[static_cast<std::size_t>(count)] = value;
  }
  if (count != 16 || !in.eof()) {
    throw std::invalid_argument("--" + flag + " needs 16 numbers (a 4x4 row-major matrix), got '" + args.get(flag, "") + "'");
  }
  return m;
}

// What to reconstruct: the sequence files, the per-frame transform and the two matrices,
// from the flags or from a case's "sweep" (preop/case_manifest.h), flags first.
struct Inputs {
  std::string bmode, doppler;  // doppler "" when not given
  std::string transform;
  Matrix4Rows image_to_probe = kIdentity4, reference_to_ras = kIdentity4;
};

Inputs inputs_of(const Arguments& args) {
  Inputs in;
  if (args.has("case")) {
    const CaseSweep sweep = read_case_sweep(read_case_manifest(args.get("case", "")));
    in = {sweep.bmode_path, sweep.doppler_path, sweep.transform, sweep.image_to_probe, sweep.reference_to_ras};
  }
  in.bmode = args.get("sequence", in.bmode);
  in.doppler = args.get("doppler-sequence", in.doppler);
  in.transform = args.get("transform", in.transform);
  in.image_to_probe = matrix_argument(args, "image-to-probe", in.image_to_probe);
  in.reference_to_ras = matrix_argument(args, "reference-to-ras", in.reference_to_ras);
  return in;
}

// The frames of `path`, their ImageToReference from the transform (times ImageToProbe).
PlusSequence read_frames(const std::string& path, const Inputs& in, FrameChannel channel) {
  PlusSequenceOptions options;
  options.transform = in.transform;
  options.channel = channel;
  PlusSequence sequence = read_plus_sequence(path, options);
  if (in.image_to_probe != kIdentity4) {
    for (TrackedFrame& f : sequence.frames) f.image_to_reference_mm = server::compose(f.image_to_reference_mm, in.image_to_probe);
  }
  return sequence;
}

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

int run_reconstruct(const Arguments& args) {
  args.check_known({"case", "sequence", "doppler-sequence", "out", "transform", "image-to-probe", "reference-to-ras",
                    "spacing-mm", "hole-fill-radius", "min-frames", "min-sweep-mm", "config", "set"});
  if ((!args.has("sequence") && !args.has("case")) || !args.has("out")) {
    throw std::invalid_argument("reconstruct needs --sequence FILE (or --case DIR) and --out DIR");
  }
  const Inputs in = inputs_of(args);
  ReconstructionOptions options = reconstruction_options(load_parameters(args).reconstruction);
  options.spacing_mm = args.get_double("spacing-mm", options.spacing_mm);
  options.hole_fill_radius_voxels = args.get_int("hole-fill-radius", options.hole_fill_radius_voxels);
  options.min_frames = args.get_int("min-frames", options.min_frames);
  options.min_sweep_length_mm = args.get_double("min-sweep-mm", options.min_sweep_length_mm);
  const Matrix4Rows& reference_to_ras = in.reference_to_ras;
  const std::filesystem::path out(args.get("out", ""));

  auto t = std::chrono::steady_clock::now();
  const PlusSequence bmode = read_frames(in.bmode, in, FrameChannel::kBmode);
  nlohmann::json summary = {{"sequence", in.bmode},
                            {"image_orientation", bmode.image_orientation},
                            {"spacing_mm", options.spacing_mm}};
  summary["read_s"] = seconds_since(t);
  t = std::chrono::steady_clock::now();
  ReconstructionReport bmode_report;
  const std::vector<int> used = usable_frames(bmode.frames, options, &bmode_report);
  const ScalarVolume grid = sweep_grid(bmode.frames, used, reference_to_ras, options);
  const ScalarVolume bmode_volume =
      reconstruct_on_grid(bmode.frames, used, reference_to_ras, grid, Compounding::kMean, options, &bmode_report);
  summary["bmode"] = report_json(bmode_report);
  summary["bmode"]["reconstruct_s"] = seconds_since(t);
  summary["grid"] = {{"size", grid.size}, {"X_ras_ijk", grid.X_ras_ijk}};

  ScalarVolume doppler_volume;
  if (!in.doppler.empty()) {
    t = std::chrono::steady_clock::now();
    const PlusSequence doppler = read_frames(in.doppler, in, FrameChannel::kDoppler);
    ReconstructionReport doppler_report;
    const std::vector<int> doppler_used = usable_frames(doppler.frames, options, &doppler_report);
    doppler_volume = reconstruct_on_grid(doppler.frames, doppler_used, reference_to_ras, grid, Compounding::kMax, options,
                                         &doppler_report);
    summary["doppler_sequence"] = in.doppler;
    summary["doppler"] = report_json(doppler_report);
    summary["doppler"]["read_and_reconstruct_s"] = seconds_since(t);
  }

  std::filesystem::create_directories(out);
  write_volume((out / "us_bmode.nii.gz").string(), bmode_volume);
  if (!doppler_volume.voxels.empty()) write_volume((out / "us_doppler.nii.gz").string(), doppler_volume);
  std::ofstream((out / "reconstruction.json").string()) << summary.dump(1) << "\n";
  spdlog::info("reconstructed {} of {} frames ({} invalid poses, {} duplicates, {} out of order skipped) onto {} x {} x {} "
               "voxels of {} mm in {}",
               bmode_report.frames_used, bmode_report.frames, bmode_report.skipped_invalid_pose,
               bmode_report.skipped_duplicate, bmode_report.skipped_out_of_order, grid.size[0], grid.size[1],
               grid.size[2], options.spacing_mm, out.string());
  return 0;
}

}  // namespace brainshift::cli
