// brainshift_daemon_bench: the daemon benchmark (server/daemon_bench.h) with the FakePipeline,
// on a synthetic session of colin27's sizes (MRI, LABELS, MRA 181x217x181; US volumes
// 100^3 float; five acquisitions), written as a recording first. The fake "solve" takes
// --solve-ms (default 300) so that TRANSFORMs stream while a registration runs. Prints the
// report JSON. With the real pipeline, call run_daemon_bench with it and the colin27
// session's recording instead.
//   brainshift_daemon_bench [--work DIR] [--solve-ms N] [--acquisitions N] [--rate TRANSFORMS_PER_S]
#include <cstdio>
#include <cstring>
#include <spdlog/spdlog.h>
#include <string>

#include "protocol/command_codec.h"
#include "protocol/image_codec.h"
#include "protocol/recording_writer.h"
#include "server/daemon_bench.h"
#include "tests/server/fake_pipeline.h"

using namespace brainshift;
namespace fs = std::filesystem;

namespace {

protocol::ImageVolume volume(std::array<std::int64_t, 3> n, double spacing_mm, std::array<double, 3> origin,
                             protocol::ScalarType type) {
  protocol::ImageVolume v;
  v.dims_ijk = n;
  v.scalar_type = type;
  v.X_ras_ijk = {spacing_mm, 0, 0, origin[0], 0, spacing_mm, 0, origin[1], 0, 0, spacing_mm, origin[2], 0, 0, 0, 1};
  v.voxels.assign(v.voxel_bytes(), std::byte{1});
  return v;
}

void write_session(const fs::path& path, int acquisitions) {
  fs::remove(path);
  protocol::RecordingWriter rec(path);
  std::int64_t t_ns = 1'700'000'000'000'000'000;
  auto add = [&](const protocol::WireMessage& m) { rec.append(protocol::Direction::kReceived, t_ns += 1'000'000, m); };
  auto env = [&](const char* device) {
    return protocol::Envelope{protocol::HeaderVersion::kV1, device, protocol::timestamp_from_ns(t_ns), 0, {}};
  };
  auto command = [&](std::uint32_t id, const std::string& name, const std::string& text) {
    add(protocol::encode_command("COMMAND", protocol::CommandMessage{id, name, 3, text}, env("CONSOLE")));
  };
  command(1, "SelectCase", "<Command Name=\"SelectCase\" Case=\"bench\"/>");
  const std::array<std::int64_t, 3> mri_n{181, 217, 181};
  const auto mri = volume(mri_n, 1.0, {-90, -126, -72}, protocol::ScalarType::kFloat32);
  const auto labels = volume(mri_n, 1.0, {-90, -126, -72}, protocol::ScalarType::kUint8);
  add(protocol::encode_image(mri, env("MRI")));
  add(protocol::encode_image(labels, env("LABELS")));
  add(protocol::encode_image(mri, env("MRA")));
  command(2, "BuildModel", "<Command Name=\"BuildModel\"/>");
  const auto us = volume({100, 100, 100}, 0.5, {-25, -25, 0}, protocol::ScalarType::kFloat32);
  for (int i = 0; i < acquisitions; ++i) {
    add(protocol::encode_image(us, env("US_DOPPLER")));
    add(protocol::encode_image(us, env("US_BMODE")));
  }
}

}  // namespace

int main(int argc, char** argv) {
  fs::path work = fs::temp_directory_path() / "brainshift-daemon-bench";
  int solve_ms = 300;
  int acquisitions = 5;
  double rate = 1000;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--work")) work = argv[i + 1];
    else if (!std::strcmp(argv[i], "--solve-ms")) solve_ms = std::stoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--acquisitions")) acquisitions = std::stoi(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--rate")) rate = std::stod(argv[i + 1]);
  }
  spdlog::set_level(spdlog::level::warn);
  const fs::path recording = work.string() + "-session.igtlrec";
  write_session(recording, acquisitions);
  server::testing::FakePipeline pipeline;
  pipeline.uninterruptible_solve_ms = solve_ms;
  server::DaemonBenchOptions options;
  options.recording = recording;
  options.work_dir = work;
  options.transforms_per_second = rate;
  std::puts(server::run_daemon_bench(options, pipeline, Parameters{}).c_str());
  fs::remove(recording);
  fs::remove_all(work);
  return 0;
}
