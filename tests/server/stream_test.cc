// Tracked 2D frames streamed to the daemon (server/README.md, "Tracked 2D frames"; issue
// 16) over loopback TCP with the FakePipeline: a sweep of a sphere, posed by TRANSFORMs
// matched by time stamp (with the tracker-to-video offset) or by the IMAGE matrix, comes
// back as RECON_BMODE / RECON_DOPPLER where the sphere is in RAS, then registers; limits,
// frames outside an acquisition, bad frames and the command errors.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <cmath>

#include "protocol/header.h"
#include "protocol/image_codec.h"
#include "protocol/query_codec.h"
#include "protocol/transform_codec.h"
#include "server/wire_volumes.h"
#include "tests/server/test_support.h"

using namespace brainshift;
using namespace brainshift::server;
using namespace brainshift::server::testing;
using json = nlohmann::json;

namespace {

constexpr double kPixelMm = 0.5;
constexpr int kPixels = 40;                          // 20 x 20 mm frames
constexpr double kStepMm = 0.25, kFrameS = 0.05;     // 5 mm/s at 20 frames/s
const std::array<double, 3> kSphereReference{1.0, 2.0, 5.0};  // in the tracker's Reference frame, mm
constexpr double kSphereRadiusMm = 4.0;
const protocol::Matrix4 kReferenceToRas{1, 0, 0, 5, 0, 1, 0, -3, 0, 0, 1, 2, 0, 0, 0, 1};
constexpr double kT0 = 1000.0;  // s, time of the first frame

std::uint64_t stamp(double t_s) { return protocol::timestamp_from_ns(static_cast<std::int64_t>(std::llround(t_s * 1e9))); }

// ImageToProbe: columns along x, rows along y, pixel (0, 0) at (-10, -10, 0) mm; the frame
// plane is the probe's z = 0.
const protocol::Matrix4 kImageToProbe{kPixelMm, 0, 0, -10, 0, kPixelMm, 0, -10, 0, 0, kPixelMm, 0, 0, 0, 0, 1};
// ProbeToReference of frame f: the probe at z = f * kStepMm.
protocol::Matrix4 probe_to_reference(int f) { return {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, f * kStepMm, 0, 0, 0, 1}; }

// Frame f: the sphere's section in the plane z = f * kStepMm, uint8 (200 inside, 50 outside).
protocol::ImageVolume frame_image(int f, const protocol::Matrix4& matrix, int components = 1) {
  protocol::ImageVolume image;
  image.dims_ijk = {kPixels, kPixels, 1};
  image.components = components;
  image.scalar_type = protocol::ScalarType::kUint8;
  image.X_ras_ijk = matrix;
  image.voxels.resize(static_cast<std::size_t>(kPixels * kPixels * components));
  for (int r = 0; r < kPixels; ++r)
    for (int c = 0; c < kPixels; ++c) {
      const double x = -10 + c * kPixelMm, y = -10 + r * kPixelMm, z = f * kStepMm;
      const bool inside = std::hypot(x - kSphereReference[0], y - kSphereReference[1], z - kSphereReference[2]) < kSphereRadiusMm;
      for (int k = 0; k < components; ++k) {
        // RGB: a red flow colour over grey inside (chroma 150), grey outside (chroma 0).
        const int value = components == 1 ? (inside ? 200 : 50) : (inside ? (k == 0 ? 200 : 50) : 50);
        image.voxels[static_cast<std::size_t>((r * kPixels + c) * components + k)] = static_cast<std::byte>(value);
      }
    }
  return image;
}

protocol::Envelope env(const std::string& device, std::uint64_t timestamp = 0) {
  return protocol::Envelope{protocol::HeaderVersion::kV1, device, timestamp, 0, {}};
}

// Streams `frames` frames of both channels under the devices of SetDeviceRole (poses as
// TRANSFORM ProbeToReference stamped `pose_delay_s` after the frames), or, with
// `pose_in_matrix`, as IMAGEs whose matrix is ImageToReference.
void stream_sweep(Client& c, int frames, double pose_delay_s, bool pose_in_matrix = false, int doppler_components = 1) {
  for (int f = 0; f < frames; ++f) {
    const double t = kT0 + f * kFrameS;
    if (pose_in_matrix) {
      const protocol::Matrix4 m = compose(probe_to_reference(f), kImageToProbe);
      c.send_image("Image_Reference", frame_image(f, m), stamp(t));
      c.send_image("Doppler_Reference", frame_image(f, m, doppler_components), stamp(t));
    } else {
      c.send(protocol::encode_transform(protocol::Pose{probe_to_reference(f)}, env("ProbeToReference", stamp(t + pose_delay_s))));
      c.send_image("Image_Probe", frame_image(f, kImageToProbe), stamp(t));
      c.send_image("Doppler_Probe", frame_image(f, kImageToProbe, doppler_components), stamp(t));
    }
  }
}

void set_roles(Client& c) {
  for (const auto& [device, role, pose] : std::vector<std::array<std::string, 3>>{
           {"Image_Probe", "US_BMODE_FRAME", "ProbeToReference"},
           {"Doppler_Probe", "US_DOPPLER_FRAME", "ProbeToReference"},
           {"Image_Reference", "US_BMODE_FRAME", ""},
           {"Doppler_Reference", "US_DOPPLER_FRAME", ""}}) {
    REQUIRE(c.command("SetDeviceRole", {{"Device", device}, {"Role", role}, {"Pose", pose}}).attribute("Status") == "SUCCESS");
  }
}

// Centroid (RAS) of the voxels above 125 of a reconstructed volume.
std::array<double, 3> bright_centroid(const protocol::ImageVolume& v) {
  REQUIRE(v.scalar_type == protocol::ScalarType::kFloat32);
  const float* voxels = reinterpret_cast<const float*>(v.voxels.data());
  std::array<double, 3> sum{0, 0, 0};
  double n = 0;
  for (std::int64_t k = 0; k < v.dims_ijk[2]; ++k)
    for (std::int64_t j = 0; j < v.dims_ijk[1]; ++j)
      for (std::int64_t i = 0; i < v.dims_ijk[0]; ++i) {
        if (voxels[(k * v.dims_ijk[1] + j) * v.dims_ijk[0] + i] <= 125) continue;
        for (int r = 0; r < 3; ++r) sum[r] += v.X_ras_ijk[4 * r] * i + v.X_ras_ijk[4 * r + 1] * j + v.X_ras_ijk[4 * r + 2] * k + v.X_ras_ijk[4 * r + 3];
        ++n;
      }
  REQUIRE(n > 0);
  return {sum[0] / n, sum[1] / n, sum[2] / n};
}

double distance_to_sphere_ras(const std::array<double, 3>& p) {
  return std::hypot(p[0] - (kSphereReference[0] + 5), p[1] - (kSphereReference[1] - 3), p[2] - (kSphereReference[2] + 2));
}

// StopAcquisition, then the job's reconstructed volumes and its Done STATUS JSON.
struct StreamOutcome {
  protocol::XmlElement reply;
  protocol::ImageVolume bmode, doppler;
  json done;
};
StreamOutcome stop_and_collect(Client& c) {
  StreamOutcome out;
  out.reply = c.command("StopAcquisition");
  REQUIRE(out.reply.attribute("Status") == "SUCCESS");
  out.bmode = protocol::decode_image(c.receive_from("IMAGE", "RECON_BMODE"));
  out.doppler = protocol::decode_image(c.receive_from("IMAGE", "RECON_DOPPLER"));
  c.receive_from("IMAGE", "DISPLACEMENT");  // then the registration's results, as for volumes
  out.done = json::parse(c.wait_job("Done").message);
  return out;
}

}  // namespace

TEST_CASE("a streamed sweep posed by TRANSFORMs is reconstructed where it is in RAS, sent back and registered",
          "[daemon][stream]") {
  TempDir store("stream");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  set_roles(c);
  c.send(protocol::encode_transform(protocol::Pose{kReferenceToRas}, env("ReferenceToRas")));
  REQUIRE(c.command("StartAcquisition").attribute("Status") == "SUCCESS");
  stream_sweep(c, 40, 0.0);
  const StreamOutcome out = stop_and_collect(c);
  CHECK(out.reply.attribute("BmodeFrames") == "40");
  CHECK(out.reply.attribute("DopplerFrames") == "40");
  CHECK(out.reply.attribute("DroppedFrames") == "0");
  CHECK(out.bmode.dims_ijk == out.doppler.dims_ijk);
  CHECK(distance_to_sphere_ras(bright_centroid(out.bmode)) < 0.3);
  CHECK(distance_to_sphere_ras(bright_centroid(out.doppler)) < 0.3);
  CHECK(out.done["reconstruction"]["bmode"]["frames_used"] == 40);
  CHECK(out.done["reconstruction"]["reference_to_ras"] == "TRANSFORM ReferenceToRas");
  std::vector<std::string> stages;
  for (const auto& s : out.done["stages"]) stages.push_back(s["name"]);
  CHECK(stages.front() == "reconstruct");
  CHECK(std::find(stages.begin(), stages.end(), "solve") != stages.end());
  // StartRegistration registers the reconstructed acquisition again, without the frames.
  REQUIRE(c.command("StartRegistration").attribute("Status") == "SUCCESS");
  CHECK(json::parse(c.wait_job("Done").message)["reconstruction"]["doppler"]["frames_used"] == 40);
}

TEST_CASE("poses are matched by time stamp with the tracker-to-video offset, unmatched frames are skipped",
          "[daemon][stream]") {
  TempDir store("stream");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  set_roles(c);
  c.send(protocol::encode_transform(protocol::Pose{kReferenceToRas}, env("ReferenceToRas")));
  SECTION("with the offset set, every frame has its pose") {
    REQUIRE(c.command("SetParameters", {{"reconstruction.time_offset_s", "0.2"}}).attribute("Status") == "SUCCESS");
    REQUIRE(c.command("StartAcquisition").attribute("Status") == "SUCCESS");
    stream_sweep(c, 40, 0.2);
    const StreamOutcome out = stop_and_collect(c);
    CHECK(out.done["reconstruction"]["bmode"]["frames_used"] == 40);
    CHECK(distance_to_sphere_ras(bright_centroid(out.bmode)) < 0.3);
  }
  SECTION("without it, frames before the first pose are skipped and the rest are posed 1 mm off") {
    REQUIRE(c.command("StartAcquisition").attribute("Status") == "SUCCESS");
    stream_sweep(c, 40, 0.2);
    const StreamOutcome out = stop_and_collect(c);
    CHECK(out.done["reconstruction"]["bmode"]["skipped_invalid_pose"] == 4);  // 0.2 s at 20 frames/s
    CHECK(out.done["reconstruction"]["frames_without_pose"] == 8);            // both channels
    // Each frame got the pose of the frame 4 before it: 4 x 0.25 mm = 1 mm lower along z.
    const auto centroid = bright_centroid(out.bmode);
    CHECK(centroid[2] == Approx(kSphereReference[2] + 2 - 1.0).margin(0.3));
  }
}

TEST_CASE("frames posed by their IMAGE matrix, colour Doppler frames are mapped to one intensity, no ReferenceToRas "
          "means the Reference frame is RAS",
          "[daemon][stream]") {
  TempDir store("stream");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  set_roles(c);
  REQUIRE(c.command("StartAcquisition").attribute("Status") == "SUCCESS");
  stream_sweep(c, 40, 0.0, true, 3);
  const StreamOutcome out = stop_and_collect(c);
  const auto centroid = bright_centroid(out.doppler);  // chroma 150 inside, 0 outside
  CHECK(std::hypot(centroid[0] - kSphereReference[0], centroid[1] - kSphereReference[1], centroid[2] - kSphereReference[2]) < 0.3);
  CHECK(out.done["reconstruction"]["reference_to_ras"] == "none received: the tracker's Reference frame is taken as RAS");
}

TEST_CASE("acquisition limits drop frames with one STATUS, too few frames fail the job naming why", "[daemon][stream]") {
  TempDir store("stream");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  set_roles(c);
  REQUIRE(c.command("SetParameters", {{"reconstruction.max_frames", "10"}}).attribute("Status") == "SUCCESS");
  REQUIRE(c.command("StartAcquisition").attribute("Status") == "SUCCESS");
  stream_sweep(c, 8, 0.0);
  const protocol::Status limit = protocol::decode_status(c.receive_from("STATUS", "Image_Probe"));
  CHECK(limit.code == 8);  // TooLarge
  CHECK_THAT(limit.message, Catch::Contains("10 frames (reconstruction.max_frames)"));
  const auto reply = c.command("StopAcquisition");
  CHECK(reply.attribute("DroppedFrames") == "6");
  const protocol::Status failed = c.wait_job("Failed");
  CHECK_THAT(failed.message, Catch::Contains("B-mode 5 usable frames"));
  CHECK_THAT(failed.message, Catch::Contains("at least 10 are needed"));
  for (const auto& f : c.skipped) CHECK(f.header.device_name != "STATUS");  // the limit was said once
}

TEST_CASE("frames outside an acquisition are ignored, said once and counted, bad frames are refused naming why",
          "[daemon][stream]") {
  TempDir store("stream");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  set_roles(c);
  for (int f = 0; f < 3; ++f) c.send_image("Image_Reference", frame_image(f, kImageToProbe), stamp(kT0 + f));
  const protocol::Status ignored = protocol::decode_status(c.receive_from("STATUS", "Image_Reference"));
  CHECK(ignored.code == 13);  // NotReady
  CHECK_THAT(ignored.message, Catch::Contains("no acquisition open"));
  c.send(protocol::encode_query("GET_STATUS", env("Q")));
  const json status = json::parse(protocol::decode_status(c.receive_from("STATUS", "Q")).message);
  for (const auto& f : c.skipped) CHECK(f.header.type != "STATUS");  // the other two: no answer
  REQUIRE(status["acquisitions"].size() == 1);
  CHECK(status["acquisitions"][0]["frames_ignored"] == 3);
  CHECK(status["acquisitions"][0]["open"] == false);

  REQUIRE(c.command("StartAcquisition").attribute("Status") == "SUCCESS");
  protocol::ImageVolume float_frame = test_volume(4, {0, 0, 0});
  float_frame.dims_ijk = {8, 8, 1};
  float_frame.voxels.resize(8 * 8 * 4);
  c.send_image("Image_Reference", float_frame);
  const protocol::Status bad = protocol::decode_status(c.receive_from("STATUS", "Image_Reference"));
  CHECK(bad.code == 0);
  CHECK_THAT(bad.message, Catch::Contains("must be 8-bit") && Catch::Contains("float32"));
  c.send_image("Image_Reference", test_volume(4, {0, 0, 0}));
  CHECK_THAT(protocol::decode_status(c.receive_from("STATUS", "Image_Reference")).message, Catch::Contains("W x H x 1"));

  // Cancel drops the open acquisition; StopAcquisition then has nothing to stop.
  REQUIRE(c.command("Cancel", {{"Case", "case1"}}).attribute("Status") == "SUCCESS");
  const auto stop = c.command("StopAcquisition");
  CHECK(stop.attribute("Status") == "FAIL");
  CHECK_THAT(*stop.attribute("Message"), Catch::Contains("no acquisition open"));
}

TEST_CASE("StartAcquisition needs a model, SetDeviceRole takes the frame roles and REFERENCE_TO_RAS", "[daemon][stream]") {
  TempDir store("stream");
  DaemonFixture d(store.path());
  Client c(d.port());
  REQUIRE(c.command("SelectCase", {{"Case", "empty"}}).attribute("Status") == "SUCCESS");
  const auto start = c.command("StartAcquisition");
  CHECK(start.attribute("Status") == "FAIL");
  CHECK_THAT(*start.attribute("Message"), Catch::Contains("has no model yet"));
  CHECK(c.command("SetDeviceRole", {{"Device", "Tracker_Patient"}, {"Role", "REFERENCE_TO_RAS"}}).attribute("Status") ==
        "SUCCESS");
  const auto posed = c.command("SetDeviceRole", {{"Device", "X"}, {"Role", "REFERENCE_TO_RAS"}, {"Pose", "P"}});
  CHECK(posed.attribute("Status") == "FAIL");
  CHECK_THAT(*posed.attribute("Message"), Catch::Contains("takes no Pose"));
}
