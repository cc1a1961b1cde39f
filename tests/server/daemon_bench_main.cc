// brainshift_daemon_bench: the daemon benchmark (server/daemon_bench.h) with the FakePipeline,
// on a synthetic session of colin27's sizes (MRI, LABELS, MRA 181x217x181; US volumes
// 100^3 float; five acquisitions), written as a recording first (server/session_builder.h). The fake "solve" takes
// --solve-ms (default 300) so that TRANSFORMs stream while a registration runs. Prints the
// report JSON. With the real pipeline, call run_daemon_bench with it and the colin27
// session's recording instead.
// --viewers N adds N viewer sessions on the case (the first times GET_STATUS while results
// stream, one every --query-ms, default 20; server/daemon_bench.h).
// --to HOST:PORT --recording FILE --case ID runs the same peers against a running daemon
// (e.g. `brainshift serve`, the product pipeline) and a recording of one of its sessions.
//   brainshift_daemon_bench [--work DIR] [--solve-ms N] [--acquisitions N] [--rate TRANSFORMS_PER_S] [--viewers N]
//                           [--query-ms N]
//                           [--to HOST:PORT --recording FILE --case ID]
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <spdlog/spdlog.h>
#include <string>

#include "cli/heap_policy.h"
#include "server/daemon_bench.h"
#include "server/session_builder.h"
#include "tests/server/fake_pipeline.h"

using namespace brainshift;
namespace fs = std::filesystem;

namespace {

template <typename T>
Volume<T> volume(std::array<std::int64_t, 3> n, double spacing_mm, std::array<double, 3> origin) {
  return make_volume<T>(n, {spacing_mm, 0, 0, origin[0], 0, spacing_mm, 0, origin[1], 0, 0, spacing_mm, origin[2], 0, 0, 0, 1},
                        T{1});
}

void write_session(const fs::path& path, int acquisitions) {
  server::SessionSpec spec;
  spec.case_id = "bench";
  const std::array<std::int64_t, 3> mri_n{181, 217, 181};
  spec.mri = volume<float>(mri_n, 1.0, {-90, -126, -72});
  spec.labels = volume<std::uint16_t>(mri_n, 1.0, {-90, -126, -72});
  spec.mra = spec.mri;
  const auto us = volume<float>({100, 100, 100}, 0.5, {-25, -25, 0});
  for (int i = 0; i < acquisitions; ++i) spec.acquisitions.emplace_back(us, us);
  server::write_session_recording(path, spec);
}

}  // namespace

int main(int argc, char** argv) {
  fs::path work = fs::temp_directory_path() / "brainshift-daemon-bench";
  int solve_ms = 300;
  int acquisitions = 5;
  double rate = 1000;
  int viewers = 0;
  int query_ms = 20;
  std::string to, given_recording, case_id = "bench";
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--work")) work = argv[i + 1];
    else if (!std::strcmp(argv[i], "--solve-ms")) solve_ms = std::stoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--acquisitions")) acquisitions = std::stoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--rate")) rate = std::stod(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--viewers")) viewers = std::stoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--query-ms")) query_ms = std::stoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--to")) to = argv[i + 1];
    else if (!std::strcmp(argv[i], "--recording")) given_recording = argv[i + 1];
    else if (!std::strcmp(argv[i], "--case")) case_id = argv[i + 1];
  }
  spdlog::set_level(spdlog::level::warn);
  // The viewers read each result set into fresh buffers. Like a console that has received
  // a result before, they reuse heap pages instead of faulting new ones in (glibc maps
  // blocks over its mmap threshold afresh each time): the daemon's policy (cli/heap_policy.h),
  // with room for one result set a viewer. Without it the first set to 8 viewers took
  // 0.8-0.9 s to arrive, the later ones 0.1-0.16 s.
  cli::reuse_large_allocations();
  cli::reserve_heap(static_cast<std::size_t>(std::max(viewers, 1)) * (std::size_t{64} << 20));
  if (!to.empty()) {
    const auto colon = to.rfind(':');
    if (colon == std::string::npos || given_recording.empty()) {
      std::fputs("--to needs HOST:PORT and --recording FILE\n", stderr);
      return 2;
    }
    server::DaemonBenchOptions options;
    options.recording = given_recording;
    options.transforms_per_second = rate;
    options.viewers = viewers;
    options.query_interval = std::chrono::milliseconds(query_ms);
    options.case_id = case_id;
    std::puts(server::run_daemon_bench_against(options, to.substr(0, colon),
                                               static_cast<std::uint16_t>(std::stoi(to.substr(colon + 1))))
                  .c_str());
    return 0;
  }
  const fs::path recording = work.string() + "-session.igtlrec";
  write_session(recording, acquisitions);
  server::testing::FakePipeline pipeline;
  pipeline.uninterruptible_solve_ms = solve_ms;
  server::DaemonBenchOptions options;
  options.recording = recording;
  options.work_dir = work;
  options.transforms_per_second = rate;
  options.viewers = viewers;
  options.query_interval = std::chrono::milliseconds(query_ms);
  options.case_id = "bench";
  std::puts(server::run_daemon_bench(options, pipeline, Parameters{}).c_str());
  fs::remove(recording);
  fs::remove_all(work);
  return 0;
}
