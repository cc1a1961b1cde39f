#include "cli/phantom_command.h"

#include "preop/phantom/phantom_case.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace brainshift::cli {

const char* const kPhantomHelp = R"(brainshift phantom - generate a phantom case with ground truth (paper §7.2)

Usage:
  brainshift phantom colin27|ellipsoid --seed S [--site SITE] --out DIR [options]

colin27 derives the labels from Debian's mricron-data Colin27 template and AAL atlas;
ellipsoid is a small procedural brain of the same structure (seconds, for tests). Both
insert a tumor at SITE, grow a vascular tree around it, render an MRA, simulate the brain
shift with a model of their own (finer voxel mesh, buoyancy loss at the craniotomy, skull
and dura elsewhere, perturbed stiffness), and simulate one tracked US acquisition of the
deformed brain (Doppler and B-mode on an oblique probe grid). DIR receives the volumes
(NIfTI), the true forward displacement field, landmarks and vessel tree before/after
(JSON), and case.json, the manifest `build-model --case` and `register` read. The same
arguments give the same files.

Options:
  --seed S          seed of every random choice (default 1)
  --site SITE       frontal | temporal | parietal (default frontal)
  --hemisphere H    right | left: the tumor's hemisphere (default right)
  --out DIR         case folder to write (required)
  --truth FAMILY    fe (default: the FE buoyancy-loss simulation above) or analytic (a
                    closed-form sag towards the craniotomy, decaying with depth, attenuated
                    near the falx, tentorium and brainstem, plus a small rotation;
                    preop/phantom/analytic_truth.h); case.json records the family and its
                    parameters under "truth"
  --amplitude MM    the shift amplitude: the FE truth scaled to this largest displacement
                    (in (0, 20]), or the analytic sag (in [0.5, 15]; default 10)
  --mesh MM         ground-truth mesh spacing (default 3.5 for colin27, 4 for ellipsoid)
  --drain-depth MM  CSF drains this far below the craniotomy (default 75 / 65)
  --craniotomy-radius MM   radius of the opening (default 35 / 30)
  --us-voxel MM     US voxel size, 0.3-0.5 mm like a reconstructed sweep (default 0.4)
  --sweep none|2d   2d: also a simulated freehand sweep of tracked 2D frames by the same
                    probe (preop/phantom/freehand_sweep.h), rendered frame by frame from
                    the deformed brain: 30 frames/s at 7.5 mm/s (0.25 mm apart) across the
                    3D grid's elevation, pixels of --us-voxel, hand tremor (0.3 mm, 0.5 deg),
                    reported poses with tracking noise (0.1 mm, 0.1 deg), 3% of the frames
                    without a pose. Written as PLUS sequences us_sweep_bmode.igs.mha and
                    us_sweep_doppler.igs.mha (per-frame ProbeToReference); case.json's
                    "sweep" holds image_to_probe and reference_to_ras (RAS = ReferenceToRas
                    * ProbeToReference * ImageToProbe * (c, r, 0, 1)), what `brainshift
                    reconstruct --case DIR` reads. The 3D volumes are written as without
                    it. Default none
  --t1 FILE, --aal FILE   Colin27 template and AAL atlas (default: mricron-data's)
  --json            print the summary (manifest keys and timings) as JSON on stdout
)";

int run_phantom(const Arguments& args) {
  args.check_known({"seed", "site", "hemisphere", "truth", "amplitude", "out", "mesh", "drain-depth", "craniotomy-radius", "us-voxel",
                    "sweep", "t1", "aal", "json", "config", "set"});
  if (args.positional().size() != 1) {
    throw std::invalid_argument("phantom needs exactly one kind (colin27 or ellipsoid), got " +
                                std::to_string(args.positional().size()) + " positional arguments");
  }
  if (!args.has("out")) throw std::invalid_argument("phantom needs --out DIR");
  PhantomCaseOptions options;
  options.kind = parse_phantom_kind(args.positional()[0]);
  const int seed = args.get_int("seed", 1);
  if (seed < 0) throw std::invalid_argument("--seed " + std::to_string(seed) + " must be >= 0");
  options.seed = static_cast<std::uint64_t>(seed);
  options.site = parse_tumor_site(args.get("site", "frontal"));
  options.tumor.hemisphere = parse_hemisphere(args.get("hemisphere", "right"));
  options.truth = parse_truth_family(args.get("truth", "fe"));
  options.amplitude_mm = args.get_double("amplitude", 0);
  if (args.has("amplitude") && !(options.amplitude_mm > 0)) {
    throw std::invalid_argument("--amplitude " + args.get("amplitude", "") + " must be > 0 mm");
  }
  options.mesh_spacing_mm = args.get_double("mesh", 0);
  options.drain_depth_mm = args.get_double("drain-depth", 0);
  options.craniotomy_radius_mm = args.get_double("craniotomy-radius", 0);
  options.ultrasound.voxel_mm = args.get_double("us-voxel", 0.4);
  options.sweep = parse_sweep_kind(args.get("sweep", "none"));
  options.colin27_t1_path = args.get("t1", "");
  options.colin27_aal_path = args.get("aal", "");

  const auto start = std::chrono::steady_clock::now();
  const PhantomCase phantom = generate_phantom_case(options);
  const auto generated = std::chrono::steady_clock::now();
  const std::string manifest = write_phantom_case(phantom, args.get("out", ""));
  const auto written = std::chrono::steady_clock::now();
  const double generate_s = std::chrono::duration<double>(generated - start).count();
  const double write_s = std::chrono::duration<double>(written - generated).count();
  const auto& f = phantom.floor;
  spdlog::info("{}: vessels {:.2f} mm, tumor {:.2f} mm initial; best rigid {:.2f} / {:.2f} mm; max shift {:.2f} mm",
               phantom.case_id, f.initial_vessel_mm, f.initial_tumor_mm, f.best_rigid_vessel_mm, f.best_rigid_tumor_mm,
               phantom.truth->report().max_displacement_mm);
  if (phantom.sweep) {
    const FreehandSweep& sweep = *phantom.sweep;
    spdlog::info("2D sweep: {} frames of {} x {} pixels, {} without a pose, generated in {:.1f} s", sweep.bmode.size(),
                 sweep.bmode.front().columns, sweep.bmode.front().rows, sweep.dropped_frames, phantom.sweep_seconds);
  }
  spdlog::info("generated in {:.1f} s, written in {:.1f} s: {}", generate_s, write_s, manifest);
  if (args.has("json")) {
    nlohmann::json summary = {{"case_id", phantom.case_id},
                              {"manifest", manifest},
                              {"initial_vessel_mm", f.initial_vessel_mm},
                              {"initial_tumor_mm", f.initial_tumor_mm},
                              {"best_rigid_vessel_mm", f.best_rigid_vessel_mm},
                              {"best_rigid_tumor_mm", f.best_rigid_tumor_mm},
                              {"joint_rigid_tumor_mm", f.joint_rigid_tumor_mm},
                              {"max_shift_mm", phantom.truth->report().max_displacement_mm},
                              {"generate_s", generate_s},
                              {"write_s", write_s}};
    if (phantom.sweep) summary["sweep_s"] = phantom.sweep_seconds;
    std::printf("%s\n", summary.dump(1).c_str());
  }
  return 0;
}

}  // namespace brainshift::cli
