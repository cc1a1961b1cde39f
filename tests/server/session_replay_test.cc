// A session written by session_builder.h and replayed in-process (the code path of
// `brainshift replay --offline`), and the wire <-> engine volume conversions it relies on.
#include <catch2/catch.hpp>

#include <cstring>
#include <nlohmann/json.hpp>

#include "protocol/image_codec.h"
#include "protocol/recording_reader.h"
#include "server/local_transport.h"
#include "server/replay.h"
#include "server/session_builder.h"
#include "server/wire_volumes.h"
#include "tests/server/test_support.h"

using namespace brainshift;
using namespace brainshift::server;
using namespace brainshift::server::testing;

namespace {

template <typename T>
Volume<T> grid(int n, std::array<double, 3> origin, T fill) {
  return make_volume<T>({n, n, n}, {2, 0, 0, origin[0], 0, 2, 0, origin[1], 0, 0, 2, origin[2], 0, 0, 0, 1}, fill);
}

// Case "c" with a 4^3 MRI (also the MRA) and labels, no acquisition yet.
SessionSpec preop_only_spec() {
  SessionSpec spec;
  spec.case_id.assign(1, 'c');  // not = "c": GCC 12 warns a false -Wrestrict there (its bug 105329)
  spec.mri = grid<float>(4, {0, 0, 0}, 1.0f);
  spec.labels = grid<std::uint16_t>(4, {0, 0, 0}, 1);
  spec.mra = spec.mri;
  return spec;
}

class CollectingWriter : public ResultWriter {
 public:
  void write_job(const ReplayJob& job) override { jobs.push_back(job); }
  std::vector<ReplayJob> jobs;
};

}  // namespace

TEST_CASE("a built session replays offline: build, then registrations continuing from the last", "[replay]") {
  TempDir dir("session");
  SessionSpec spec;
  spec.case_id = "phantom";
  spec.mri = grid<float>(8, {-8, -8, -8}, 5.0f);
  spec.labels = grid<std::uint16_t>(8, {-8, -8, -8}, 1);
  spec.mra = spec.mri;
  spec.acquisitions.emplace_back(grid<float>(6, {2, 0, 0}, 1.0f), grid<float>(6, {0, 0, 0}, 1.0f));
  spec.acquisitions.emplace_back(grid<float>(6, {2, 0, 0}, 1.0f), grid<float>(6, {0, 0, 0}, 1.0f));
  spec.continue_from_last = true;
  spec.parameter_overrides = {{"constraints.outlier_threshold_mm", "3"}};
  const auto recording = dir.path() / "session.igtlrec";
  write_session_recording(recording, spec);

  FakePipeline pipeline;
  ServiceOptions options;
  options.store_dir = dir.path() / "store";
  Service service(options, pipeline, Parameters{});
  LocalTransport transport(service);
  CollectingWriter writer;
  const ReplaySummary summary = replay_recording(recording, transport, writer, ReplayOptions{});
  CHECK(summary.problems.empty());
  CHECK(summary.messages_sent == 11);  // Select, Set, MRI, LABELS, MRA, Build, D, B, Continue, D, B
  REQUIRE(writer.jobs.size() == 3);
  CHECK(writer.jobs[0].kind == "build");
  for (const auto& job : writer.jobs) CHECK(job.state == "Done");
  std::vector<float> u_x;
  for (int j = 1; j < 3; ++j) {
    REQUIRE(writer.jobs[j].results.size() == 6);
    const auto& f = writer.jobs[j].results[0];
    REQUIRE(f.header.device_name == "DISPLACEMENT");
    u_x.push_back(first_vector(protocol::decode_image(f))[0]);
  }
  // s = 3 / 1.5 = 2, c_doppler - c_bmode = 2 mm: 4 mm, then 4 + 4 when continuing.
  CHECK(u_x[0] == Approx(4.0f));
  CHECK(u_x[1] == Approx(8.0f));
}

TEST_CASE("a real-speed replay gives the same results as a fast one", "[replay]") {
  TempDir dir("session");
  SessionSpec spec = preop_only_spec();
  spec.acquisitions.emplace_back(grid<float>(3, {1, 0, 0}, 1.0f), grid<float>(3, {0, 0, 0}, 1.0f));
  write_session_recording(dir.path() / "s", spec);
  std::vector<std::vector<std::byte>> bodies;
  for (bool real : {false, true}) {
    FakePipeline pipeline;
    ServiceOptions options;
    options.store_dir = dir.path() / (real ? "real" : "fast");
    Service service(options, pipeline, Parameters{});
    LocalTransport transport(service);
    CollectingWriter writer;
    ReplayOptions replay;
    replay.real_speed = real;
    replay_recording(dir.path() / "s", transport, writer, replay);
    REQUIRE(writer.jobs.size() == 2);
    REQUIRE(writer.jobs[1].results.size() == 6);
    bodies.push_back(writer.jobs[1].results[0].body);
  }
  CHECK(bodies[0] == bodies[1]);
}

TEST_CASE("the same spec writes the same recording bytes", "[replay]") {
  TempDir dir("session");
  SessionSpec spec = preop_only_spec();
  write_session_recording(dir.path() / "a", spec);
  write_session_recording(dir.path() / "b", spec);
  CHECK(std::filesystem::file_size(dir.path() / "a") == std::filesystem::file_size(dir.path() / "b"));
  protocol::RecordingReader ra(dir.path() / "a"), rb(dir.path() / "b");
  int n = 0;
  for (auto a = ra.next(), b = rb.next(); a || b; a = ra.next(), b = rb.next(), ++n) {
    REQUIRE(a);
    REQUIRE(b);
    CHECK(a->message == b->message);
    CHECK(a->arrival_time_ns == b->arrival_time_ns);
  }
  CHECK(n == 5);
  spec.case_id = "../x";
  CHECK_THROWS_AS(write_session_recording(dir.path() / "c", spec), std::invalid_argument);
}

TEST_CASE("wire volumes: float, label and vector volumes round trip, bad labels are named", "[wire]") {
  const auto labels = grid<std::uint16_t>(3, {1, 2, 3}, 40000);
  const auto back = to_label_volume(from_label_volume(labels), "LABELS");
  CHECK(back.voxels == labels.voxels);
  CHECK(back.X_ras_ijk == labels.X_ras_ijk);
  auto mri = grid<float>(3, {0, 0, 0}, 0.5f);
  mri.voxels[4] = -2.25f;
  CHECK(to_scalar_volume(from_scalar_volume(mri), "MRI").voxels == mri.voxels);
  const auto field = from_vector_volume(grid<std::array<float, 3>>(2, {0, 0, 0}, {1, -2, 3}));
  CHECK(field.components == 3);
  CHECK(first_vector(field) == std::array<float, 3>{1, -2, 3});
  protocol::ImageVolume negative = test_volume(2, {0, 0, 0});
  negative.scalar_type = protocol::ScalarType::kInt16;
  negative.voxels.assign(negative.voxel_bytes(), std::byte{0xff});  // -1 everywhere
  CHECK_THROWS_WITH(to_label_volume(negative, "LABELS"), Catch::Contains("label -1 at voxel 0"));
  CHECK_THROWS_WITH(to_scalar_volume(field, "MRI"), Catch::Contains("3 components"));
}

TEST_CASE("skeletons travel as POLYDATA lines with radii", "[wire]") {
  SkeletonGraph g;
  g.points_ras_mm = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}};
  g.edges = {{0, 1}, {1, 2}};
  g.radii_mm = {0.5, 0.75, 1.0};
  const SkeletonGraph back = mesh_to_skeleton(skeleton_to_mesh(g), "MRA_VESSELS");
  CHECK(back.points_ras_mm == g.points_ras_mm);
  CHECK(back.edges == g.edges);
  CHECK(back.radii_mm == g.radii_mm);
  CHECK_THROWS_WITH(mesh_to_skeleton(protocol::PolyMesh{}, "MRA_VESSELS"), Catch::Contains("no lines"));
}

TEST_CASE("an IMAGE matrix in a probe frame composes with the probe pose", "[wire]") {
  const protocol::Matrix4 X_ras_probe = {0, -1, 0, 10, 1, 0, 0, 20, 0, 0, 1, 30, 0, 0, 0, 1};  // 90 deg about z
  const protocol::Matrix4 X_probe_ijk = {0.5, 0, 0, 1, 0, 0.5, 0, 2, 0, 0, 0.5, 3, 0, 0, 0, 1};
  const protocol::Matrix4 X = compose(X_ras_probe, X_probe_ijk);
  // Voxel (0,0,0) at probe (1,2,3) -> RAS (10 - 2, 20 + 1, 30 + 3); axis i along RAS +y.
  CHECK(X[3] == Approx(8));
  CHECK(X[7] == Approx(21));
  CHECK(X[11] == Approx(33));
  CHECK(X[4] == Approx(0.5));
  CHECK(X[0] == Approx(0));
}

namespace {

// 12 frames 1 mm apart along z, 20 frames/s, frame 5 without a tracked pose.
SweepStream twelve_frame_sweep() {
  SweepStream sweep;
  sweep.image_to_probe = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1};  // 1 mm pixels, no normal column
  sweep.reference_to_ras = {1, 0, 0, 1, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  for (int f = 0; f < 12; ++f) {
    TrackedFrame frame;
    frame.columns = frame.rows = 10;
    frame.pixels.assign(100, static_cast<std::uint8_t>(10 * f));
    frame.timestamp_s = 0.05 * f;
    frame.image_to_reference_mm = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 1.0 * f, 0, 0, 0, 1};  // ProbeToReference
    frame.pose_valid = f != 5;  // the tracker lost the probe once: no TRANSFORM for frame 5
    sweep.bmode.push_back(frame);
    sweep.doppler.push_back(frame);
  }
  return sweep;
}

}  // namespace

TEST_CASE("a session streaming a 2D sweep replays offline: reconstructed volumes, then the registration", "[replay]") {
  TempDir dir("session");
  SessionSpec spec = preop_only_spec();
  spec.sweep = twelve_frame_sweep();
  write_session_recording(dir.path() / "s", spec);

  FakePipeline pipeline;
  ServiceOptions options;
  options.store_dir = dir.path() / "store";
  Service service(options, pipeline, Parameters{});
  LocalTransport transport(service);
  CollectingWriter writer;
  const ReplaySummary summary = replay_recording(dir.path() / "s", transport, writer, ReplayOptions{});
  CHECK(summary.problems.empty());
  // Select, MRI, LABELS, MRA, Build, ReferenceToRas, 2 SetDeviceRole, Start, 11 poses + 24 frames, Stop.
  CHECK(summary.messages_sent == 5 + 4 + 11 + 24 + 1);
  REQUIRE(writer.jobs.size() == 2);
  const ReplayJob& job = writer.jobs[1];
  CHECK(job.state == "Done");
  REQUIRE(job.results.size() == 8);
  CHECK(job.results[0].header.device_name == "RECON_BMODE");
  CHECK(job.results[1].header.device_name == "RECON_DOPPLER");
  CHECK(job.results[2].header.device_name == "DISPLACEMENT");
  // Frame 5's pose is interpolated from its neighbours' (0.05 s away each, within
  // reconstruction.max_pose_gap_s): all 12 frames are used, and the volume spans z = 0..11
  // mm of the Reference frame, x shifted by ReferenceToRas.
  const protocol::ImageVolume bmode = protocol::decode_image(job.results[0]);
  CHECK(bmode.X_ras_ijk[3] == Approx(1.0));
  const auto spacing = bmode.spacing_mm();
  CHECK(static_cast<double>(bmode.dims_ijk[1] - 1) * spacing[1] == Approx(11.0));
}

TEST_CASE("a sweep whose tracker runs ahead of its video is posed right with reconstruction.time_offset_s", "[replay]") {
  TempDir dir("session");
  SessionSpec spec = preop_only_spec();
  spec.sweep = twelve_frame_sweep();
  spec.sweep->tracker_offset_s = 0.1;  // two frames
  write_session_recording(dir.path() / "s", spec);
  for (const double offset : {0.0, 0.1}) {
    FakePipeline pipeline;
    ServiceOptions options;
    options.store_dir = dir.path() / ("store" + std::to_string(offset));
    Parameters parameters;
    parameters.reconstruction.time_offset_s = offset;
    Service service(options, pipeline, parameters);
    LocalTransport transport(service);
    CollectingWriter writer;
    replay_recording(dir.path() / "s", transport, writer, ReplayOptions{});
    REQUIRE(writer.jobs.size() == 2);
    const auto status = nlohmann::json::parse(writer.jobs[1].final_status_json);
    CAPTURE(offset, status.dump());
    // Without the offset the first two frames come before the first pose: no pose, skipped.
    CHECK(status["reconstruction"]["bmode"]["frames_used"] == (offset == 0 ? 10 : 12));
  }
}
