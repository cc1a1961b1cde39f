// brainshift: the single command-line entry point. `brainshift --help` lists the
// subcommands; `brainshift <command> --help` documents each.
#include "cli/bench_engine.h"
#include "cli/build_model_command.h"
#include "cli/command_line.h"
#include "cli/evaluate_command.h"
#include "cli/heap_policy.h"
#include "cli/phantom_command.h"
#include "cli/product_pipeline.h"
#include "cli/reconstruct_command.h"
#include "cli/register_command.h"
#include "cli/replay_command.h"
#include "cli/serve_command.h"
#include "cli/session_command.h"
#include "cli/status_command.h"
#include "cli/sweep_command.h"
#include "cli/validate_command.h"
#include "cli/ablate_command.h"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>
#include <string>
#include <vector>

namespace {

const char* const kHelp = R"(brainshift - brain-shift compensation from tracked intraoperative ultrasound

Usage: brainshift <command> [options]    (brainshift <command> --help for details)

Commands:
  serve           run the OpenIGTLink daemon (model upload, registration, results)
  session         write a console session recording for a case folder
  replay FILE     replay a recorded session (--to HOST:PORT or --offline)
  status          ask a running daemon for its status (--to HOST:PORT)
  phantom         generate a phantom case (colin27 or ellipsoid) with ground truth
  build-model     build a patient model bundle from MRI, labels and MRA (preop)
  register        correct the brain shift from one tracked US acquisition (intraop)
  reconstruct     US volumes from a freehand sweep of tracked 2D frames (PLUS sequence files)
  evaluate        score displacement fields against ground truth (phantom or landmarks)
  sweep robustness  the paper's Fig. 12 noise grid on a phantom, ours and rigid (CSV, PNG)
  sweep speed-accuracy  intraop time against tumor error per configuration, rigid and elastix (CSV, PNG)
  validate        the validation suite: ours, rigid and elastix on phantom cases (CSV, Markdown, PNG)
  ablate          what each constraint contributes on one case: footprint, vessels, all, rigid
  bench engine    time the biomechanical engine on procedural meshes

Options common to all commands:
  --config FILE     parameter file (default: config/brainshift.yaml of the source tree)
  --set KEY=VALUE   override one parameter, e.g. --set solver.max_steps=10 (repeatable)
)";

}  // namespace

int main(int argc, char** argv) {
  brainshift::cli::reuse_large_allocations();
  spdlog::set_default_logger(spdlog::stderr_color_mt("brainshift"));  // stdout stays for results
  std::vector<std::string> args(argv + 1, argv + argc);
  try {
    if (args.empty() || args[0] == "--help" || args[0] == "help") {
      std::fputs(kHelp, stdout);
      return args.empty() ? 2 : 0;
    }
    if (args[0] == "bench") {
      if (args.size() < 2 || args[1] == "--help") {
        std::fputs(brainshift::cli::kBenchEngineHelp, stdout);
        return args.size() < 2 ? 2 : 0;
      }
      if (args[1] != "engine") throw std::invalid_argument("unknown benchmark '" + args[1] + "' (known: engine)");
      const brainshift::cli::Arguments rest(std::vector<std::string>(args.begin() + 2, args.end()));
      if (rest.has("help")) {
        std::fputs(brainshift::cli::kBenchEngineHelp, stdout);
        return 0;
      }
      return brainshift::cli::run_bench_engine(rest);
    }
    const brainshift::cli::Arguments rest(std::vector<std::string>(args.begin() + 1, args.end()));
    const auto run = [&](const char* help, int (*command)(const brainshift::cli::Arguments&)) {
      if (rest.has("help")) {
        std::fputs(help, stdout);
        return 0;
      }
      return command(rest);
    };
    if (args[0] == "serve") {
      if (rest.has("help")) return std::fputs(brainshift::cli::kServeHelp, stdout), 0;
      return brainshift::cli::run_serve(rest, brainshift::cli::make_product_pipeline);
    }
    if (args[0] == "replay") {
      if (rest.has("help")) return std::fputs(brainshift::cli::kReplayHelp, stdout), 0;
      return brainshift::cli::run_replay(rest, brainshift::cli::make_product_pipeline);
    }
    if (args[0] == "status") return run(brainshift::cli::kStatusHelp, brainshift::cli::run_status);
    if (args[0] == "sweep") return run(brainshift::cli::kSweepHelp, brainshift::cli::run_sweep);
    if (args[0] == "session") return run(brainshift::cli::kSessionHelp, brainshift::cli::run_session);
    if (args[0] == "phantom") return run(brainshift::cli::kPhantomHelp, brainshift::cli::run_phantom);
    if (args[0] == "build-model") return run(brainshift::cli::kBuildModelHelp, brainshift::cli::run_build_model);
    if (args[0] == "register") return run(brainshift::cli::kRegisterHelp, brainshift::cli::run_register);
    if (args[0] == "reconstruct") return run(brainshift::cli::kReconstructHelp, brainshift::cli::run_reconstruct);
    if (args[0] == "evaluate") return run(brainshift::cli::kEvaluateHelp, brainshift::cli::run_evaluate);
    if (args[0] == "validate") return run(brainshift::cli::kValidateHelp, brainshift::cli::run_validate);
    if (args[0] == "ablate") return run(brainshift::cli::kAblateHelp, brainshift::cli::run_ablate);
    throw std::invalid_argument("unknown command '" + args[0] + "' (see brainshift --help)");
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
