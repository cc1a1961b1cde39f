// The daemon over loopback TCP with the FakePipeline: queries, commands in both forms,
// preop upload and build, intraop registration and its results, several clients, job
// policies, parameters, restart survival and clean shutdown (server/README.md).
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <map>

#include "protocol/image_codec.h"
#include "protocol/polydata_codec.h"
#include "protocol/query_codec.h"
#include "protocol/string_codec.h"
#include "protocol/transform_codec.h"
#include "tests/server/test_support.h"

using namespace brainshift;
using namespace brainshift::server;
using namespace brainshift::server::testing;
using brainshift::protocol::HeaderVersion;
using json = nlohmann::json;

namespace {

protocol::Envelope env(const std::string& device, HeaderVersion v = HeaderVersion::kV1) {
  return protocol::Envelope{v, device, 0, 0, {}};
}

// A larger MRI and label map (10^3 voxels) for the case, so that a rebuild changes the model.
void upload_larger_preop(Client& c) {
  CHECK(c.upload_image("MRI", test_volume(10, {-8, -8, -8})).code == 1);
  CHECK(c.upload_image("LABELS", test_labels(10, {-8, -8, -8})).code == 1);
}

// No temporary (dot) file is left in a case folder.
void check_no_leftovers(const std::filesystem::path& case_dir) {
  for (const auto& e : std::filesystem::directory_iterator(case_dir)) {
    CHECK_FALSE(e.path().filename().string().starts_with("."));
  }
}

}  // namespace

TEST_CASE("GET_STATUS is answered by a STATUS OK with the daemon state as JSON", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  c.send(protocol::encode_query("GET_STATUS", env("Q1")));
  const protocol::Frame f = c.receive_from("STATUS", "Q1");
  const protocol::Status s = protocol::decode_status(f);
  CHECK(s.code == 1);
  const json j = json::parse(s.message);
  CHECK(j["daemon"] == "brainshift");
  CHECK(j["pipeline"] == "fake pipeline (tests/server)");
  CHECK(j["sessions"] == 1);
  CHECK(j["jobs"].empty());
}

TEST_CASE("GET_CAPABIL lists the accepted message types", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  c.send(protocol::encode_query("GET_CAPABIL", env("Q")));
  const auto types = protocol::decode_capability(c.receive_from("CAPABILITY", "Q"));
  for (const char* t : {"IMAGE", "POLYDATA", "TRANSFORM", "STRING", "COMMAND", "GET_STATUS", "GET_CAPABIL"}) {
    CAPTURE(t);
    CHECK(std::find(types.begin(), types.end(), t) != types.end());
  }
}

TEST_CASE("a v2 peer is answered in v2, a v1 peer in v1", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  for (auto v : {HeaderVersion::kV1, HeaderVersion::kV2}) {
    Client c(d.port(), v);
    c.send(protocol::encode_query("GET_STATUS", env("Q", v)));
    CHECK(c.receive_from("STATUS", "Q").header.version == v);
    const auto reply = c.command("ListCases");
    CHECK(reply.attribute("Status") == "SUCCESS");
  }
}

TEST_CASE("commands work as COMMAND and as legacy CMD_/ACK_ STRING", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  for (bool legacy : {false, true}) {
    CAPTURE(legacy);
    const auto reply = c.command("SelectCase", {{"Case", legacy ? "legacy_case" : "plus_case"}}, legacy);
    CHECK(reply.name == "CommandReply");
    CHECK(reply.attribute("Name") == "SelectCase");
    CHECK(reply.attribute("Status") == "SUCCESS");
    CHECK(reply.attribute("HasModel") == "false");
  }
  const auto unknown = c.command("Frobnicate");
  CHECK(unknown.attribute("Status") == "FAIL");
  CHECK_THAT(*unknown.attribute("Message"), Catch::Contains("unknown command 'Frobnicate'"));
  CHECK_THAT(*unknown.attribute("Message"), Catch::Contains("StartRegistration"));
}

TEST_CASE("Help lists every command with its usage, an unknown command names the known ones", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  const auto help = c.command("Help");
  REQUIRE(help.attribute("Status") == "SUCCESS");
  const json usage = json::parse(help.attribute("Message").value_or("{}"));
  for (const char* name : {"ListCases", "SelectCase", "BuildModel", "StartRegistration", "Cancel", "ContinueFromLast",
                           "ResetToPreop", "Subscribe", "Unsubscribe", "GetStatus", "GetParameters", "SetParameters",
                           "SetDeviceRole", "Help"}) {
    CAPTURE(name);
    REQUIRE(usage.contains(name));
    CHECK_FALSE(usage[name].get<std::string>().empty());
  }
  const auto unknown = c.command("Frobnicate");
  CHECK(unknown.attribute("Status") == "FAIL");
  CHECK_THAT(unknown.attribute("Message").value_or(""), Catch::Contains("unknown command 'Frobnicate'") &&
                                                           Catch::Contains("Subscribe") && Catch::Contains("Help"));
}

TEST_CASE("upload, build, register: results come back on the MRI grid with the job's STATUS stream", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  const auto list = c.command("ListCases");
  CHECK(list.attribute("Cases") == "case1");

  send_acquisition(c, {0, 0, 0}, {-2, 4, 6});
  const protocol::Status done = c.wait_job("Done");
  std::vector<protocol::Frame> frames = c.skipped;  // everything before the Done
  std::vector<std::string> jobs, results;
  for (const auto& f : frames) {
    if (f.header.device_name == "JOB") jobs.push_back(protocol::decode_status(f).error_name);
    if (f.header.type == "IMAGE" || f.header.type == "POLYDATA" || f.header.device_name == "PROVENANCE") {
      results.push_back(f.header.device_name);
    }
  }
  REQUIRE(jobs.size() >= 2);
  CHECK(jobs.front() == "Queued");
  for (std::size_t i = 1; i < jobs.size(); ++i) CHECK(jobs[i] == "Running");
  CHECK(results == std::vector<std::string>{"DISPLACEMENT", "WARPED_MRI", "SURFACE", "VESSELS", "TUMOR", "PROVENANCE"});
  const json j = json::parse(done.message);
  CHECK(j["kind"] == "register");
  CHECK(j["case"] == "case1");
  std::vector<std::string> stages;
  for (const auto& s : j["stages"]) stages.push_back(s["name"]);
  // The pipeline's stages, then the daemon's own.
  CHECK(stages == std::vector<std::string>{"extract_vessels", "solve", "warp", "send_results"});
  for (const auto& s : j["stages"]) CHECK(s["seconds"].get<double>() >= 0);

  const auto by_name = [&](const std::string& device) {
    return *std::find_if(frames.begin(), frames.end(), [&](const protocol::Frame& f) { return f.header.device_name == device; });
  };
  const protocol::ImageVolume field = protocol::decode_image(by_name("DISPLACEMENT"));
  // u = c_doppler - c_bmode = (2, -4, -6) mm (fake_pipeline.h), on the 8^3 MRI grid.
  const auto u = first_vector(field);
  CHECK(u[0] == Approx(2.0f));
  CHECK(u[1] == Approx(-4.0f));
  CHECK(u[2] == Approx(-6.0f));
  CHECK(field.components == 3);
  CHECK(field.scalar_type == protocol::ScalarType::kFloat32);
  CHECK(field.dims_ijk == std::array<std::int64_t, 3>{8, 8, 8});
  CHECK(protocol::decode_image(by_name("WARPED_MRI")).dims_ijk == std::array<std::int64_t, 3>{8, 8, 8});
  CHECK(protocol::decode_polydata(by_name("SURFACE")).triangles.size() == 1);
  CHECK(protocol::decode_polydata(by_name("VESSELS")).lines.size() == 1);
  CHECK(json::parse(protocol::decode_string(by_name("PROVENANCE")).text)["case"] == "case1");
}

TEST_CASE("ready meshes and skeletons upload as POLYDATA, MRA_VESSELS replaces the MRA", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  c.command("SelectCase", {{"Case", "meshes"}});
  CHECK(c.upload_image("MRI", test_volume(8, {-8, -8, -8})).code == 1);
  CHECK(c.upload_image("LABELS", test_labels(8, {-8, -8, -8})).code == 1);
  protocol::PolyMesh vessels;
  vessels.p_ras = {{0, 0, 0}, {0, 0, 5}, {0, 5, 5}};
  vessels.lines = {{0, 1, 2}};
  vessels.point_scalars = {1.0f, 0.8f, 0.6f};
  vessels.scalars_name = "radius_mm";
  c.send(protocol::encode_polydata(vessels, env("MRA_VESSELS")));
  CHECK(protocol::decode_status(c.receive_from("STATUS", "MRA_VESSELS")).code == 1);
  protocol::PolyMesh surface;
  surface.p_ras = {{0, 0, 0}, {10, 0, 0}, {0, 10, 0}};
  surface.triangles = {{0, 1, 2}};
  c.send(protocol::encode_polydata(surface, env("BRAIN_MESH")));
  CHECK(protocol::decode_status(c.receive_from("STATUS", "BRAIN_MESH")).code == 1);
  c.send(protocol::encode_polydata(vessels, env("TUMOR_MESH")));  // lines, no triangles
  const protocol::Status bad = protocol::decode_status(c.receive_from("STATUS", "TUMOR_MESH"));
  CHECK(bad.code == protocol::status_for(protocol::ErrorKind::kInvalidInput, "").code);
  CHECK_THAT(bad.message, Catch::Contains("no triangles"));
  c.send(protocol::encode_polydata(surface, env("SOMETHING")));
  CHECK(protocol::decode_status(c.receive_from("STATUS", "SOMETHING")).code ==
        protocol::status_for(protocol::ErrorKind::kInvalidInput, "").code);
  CHECK(c.command("BuildModel").attribute("Status") == "SUCCESS");
  CHECK(c.wait_job("Done").code == 1);
  const auto summary = d.daemon().service().store().find("meshes");
  REQUIRE(summary);
  CHECK(summary->preop == std::vector<std::string>{"BRAIN_MESH", "LABELS", "MRA_VESSELS", "MRI"});
}

TEST_CASE("results carry the acquisition's time stamp", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  const std::uint64_t stamp = protocol::timestamp_from_ns(1'600'000'000'123'000'000);
  send_acquisition(c, {0, 0, 0}, {0, 0, 0}, stamp);
  CHECK(c.receive_from("IMAGE", "DISPLACEMENT").header.timestamp == stamp);
}

TEST_CASE("a provenance over the STRING limit arrives as valid JSON keeping its summary", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  d.pipeline().provenance_padding_bytes = 70000;
  Client c(d.port());
  upload_and_build(c, "case1");
  send_acquisition(c, {0, 0, 0}, {0, 0, 0});
  const json p = json::parse(receive_results(c).provenance);
  CHECK_THAT(p["error"].get<std::string>(), Catch::Contains("exceeds the STRING limit"));
  CHECK(p["summary"] == "fake correction");
}

TEST_CASE("an IMAGE may take its pose from a TRANSFORM named after the colon", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  protocol::Pose pose;
  pose.X_ras_device = {1, 0, 0, 10, 0, 1, 0, 20, 0, 0, 1, 30, 0, 0, 0, 1};  // probe at (10, 20, 30) mm
  c.send(protocol::encode_transform(pose, env("Probe")));
  c.send_image("US_DOPPLER:Probe", test_volume(6, {0, 0, 0}));
  c.send_image("US_BMODE", test_volume(6, {0, 0, 0}));
  const auto u = first_vector(receive_results(c).displacement);
  CHECK(u[0] == Approx(10.0f));
  CHECK(u[1] == Approx(20.0f));
  CHECK(u[2] == Approx(30.0f));
}

TEST_CASE("an IMAGE referring to a TRANSFORM never received is refused with NotFound", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  c.send_image("US_DOPPLER:Ghost", test_volume(6, {0, 0, 0}));
  const protocol::Status s = protocol::decode_status(c.receive_from("STATUS", "US_DOPPLER:Ghost"));
  CHECK(s.code == protocol::status_for(protocol::ErrorKind::kNotFound, "").code);
  CHECK_THAT(s.message, Catch::Contains("'Ghost'"));
}

TEST_CASE("an IMAGE posed by a singular TRANSFORM is refused naming both", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  protocol::Pose flat;  // the probe's z axis collapsed: no volume maps to RAS through it
  flat.X_ras_device[10] = 0;
  c.send(protocol::encode_transform(flat, env("Probe")));
  c.send_image("US_DOPPLER:Probe", test_volume(6, {0, 0, 0}));
  const protocol::Status s = protocol::decode_status(c.receive_from("STATUS", "US_DOPPLER:Probe"));
  CHECK(s.code == protocol::status_for(protocol::ErrorKind::kInvalidInput, "").code);
  CHECK_THAT(s.message, Catch::Contains("TRANSFORM 'Probe'") && Catch::Contains("column 2"));
  CHECK(c.command("GetStatus").attribute("Status") == "SUCCESS");  // the session goes on
}

TEST_CASE("SetDeviceRole maps a third-party device name to a role", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  CHECK(c.command("SetDeviceRole", {{"Device", "ImagerClient"}, {"Role", "US_DOPPLER"}}).attribute("Status") == "SUCCESS");
  CHECK(c.command("SetDeviceRole", {{"Device", "X"}, {"Role", "NOSUCH"}}).attribute("Status") == "FAIL");
  c.send_image("ImagerClient", test_volume(6, {2, 0, 0}));
  c.send_image("US_BMODE", test_volume(6, {0, 0, 0}));
  CHECK(first_vector(receive_results(c).displacement)[0] == Approx(2.0f));
}

TEST_CASE("ContinueFromLast starts from the last result, ResetToPreop returns to the preop model", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  send_acquisition(c, {1, 0, 0}, {0, 0, 0});
  CHECK(first_vector(receive_results(c).displacement)[0] == Approx(1.0f));
  c.wait_job("Done");
  CHECK(c.command("ContinueFromLast").attribute("HasResult") == "true");
  send_acquisition(c, {1, 0, 0}, {0, 0, 0});
  CHECK(first_vector(receive_results(c).displacement)[0] == Approx(2.0f));
  c.wait_job("Done");
  CHECK(d.pipeline().registrations_continued == 1);
  CHECK(c.command("ResetToPreop").attribute("Status") == "SUCCESS");
  send_acquisition(c, {1, 0, 0}, {0, 0, 0});
  CHECK(first_vector(receive_results(c).displacement)[0] == Approx(1.0f));
  // StartRegistration re-runs the last acquisition.
  c.wait_job("Done");
  const auto again = c.command("StartRegistration");
  CHECK(again.attribute("Status") == "SUCCESS");
  CHECK(first_vector(receive_results(c).displacement)[0] == Approx(1.0f));
}

TEST_CASE("intraop parameters change during surgery, model parameters are refused or rebuild", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  const auto set = c.command("SetParameters", {{"constraints.outlier_threshold_mm", "3.0"}});
  CHECK(set.attribute("Status") == "SUCCESS");
  const auto get = c.command("GetParameters");
  CHECK(std::stod(*get.attribute("constraints.outlier_threshold_mm")) == 3.0);
  send_acquisition(c, {1, 0, 0}, {0, 0, 0});
  CHECK(first_vector(receive_results(c).displacement)[0] == Approx(2.0f));  // s = 3 / 1.5
  c.wait_job("Done");

  const auto refused = c.command("SetParameters", {{"material.poisson_ratio", "0.4"}});
  CHECK(refused.attribute("Status") == "FAIL");
  CHECK_THAT(*refused.attribute("Message"), Catch::Contains("material.poisson_ratio") && Catch::Contains("rebuild"));
  CHECK(std::stod(*c.command("GetParameters").attribute("material.poisson_ratio")) == 0.45);
  const auto bad = c.command("SetParameters", {{"constraints.outlier_threshold_mm", "-1"}});
  CHECK(bad.attribute("Status") == "FAIL");
  CHECK_THAT(*bad.attribute("Message"), Catch::Contains("outlier_threshold_mm"));
  const auto unknown = c.command("SetParameters", {{"solver.nosuch", "1"}});
  CHECK(unknown.attribute("Status") == "FAIL");

  const int builds = d.pipeline().builds_started;
  const auto rebuild = c.command("SetParameters", {{"material.poisson_ratio", "0.4"}, {"Rebuild", "true"}});
  CHECK(rebuild.attribute("Status") == "SUCCESS");
  CHECK(rebuild.attribute("JobId"));
  const protocol::Status done = c.wait_job("Done");
  CHECK(json::parse(done.message)["kind"] == "build");
  CHECK(d.pipeline().builds_started == builds + 1);
  CHECK(std::stod(*c.command("GetParameters").attribute("material.poisson_ratio")) == 0.4);
}

TEST_CASE("a model build of one case does not hold back the registration of another", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client planning(d.port());
  Client console(d.port());
  upload_and_build(console, "surgery");
  upload_and_build(planning, "tomorrow");  // builds once, then again held
  d.pipeline().build_gate.close();
  CHECK(planning.command("BuildModel").attribute("Status") == "SUCCESS");
  REQUIRE(d.pipeline().build_gate.wait_entered(kWait));
  console.command("SelectCase", {{"Case", "surgery"}});
  send_acquisition(console, {3, 0, 0}, {0, 0, 0});
  CHECK(first_vector(receive_results(console).displacement)[0] == Approx(3.0f));
  console.wait_job("Done");  // the console is on "surgery": this is the registration's
  // The build is still held: it is running while the registration finished.
  console.send(protocol::encode_query("GET_STATUS", env("Q")));
  const json st = json::parse(protocol::decode_status(console.receive_from("STATUS", "Q")).message);
  REQUIRE(st["jobs"].size() == 1);
  CHECK(st["jobs"][0]["kind"] == "build");
  CHECK(st["jobs"][0]["state"] == "Running");
  d.pipeline().build_gate.open();
  CHECK(json::parse(planning.wait_job("Done").message)["case"] == "tomorrow");
}

TEST_CASE("a new acquisition while one runs supersedes it (latest wins), Cancel stops a job", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  d.pipeline().register_gate.close();
  send_acquisition(c, {1, 0, 0}, {0, 0, 0});
  REQUIRE(d.pipeline().register_gate.wait_entered(kWait));
  const protocol::Status first = c.wait_job("Queued");
  d.pipeline().register_gate.close();  // still closed; counts the next job's arrival
  send_acquisition(c, {5, 0, 0}, {0, 0, 0});
  const protocol::Status cancelled = c.wait_job("Cancelled");
  CHECK(cancelled.subcode == first.subcode);
  CHECK_THAT(cancelled.message, Catch::Contains("superseded"));
  REQUIRE(d.pipeline().register_gate.wait_entered(kWait));
  const auto reply = c.command("Cancel");
  CHECK(reply.attribute("Cancelled") == "1");
  const protocol::Status second = c.wait_job("Cancelled");
  CHECK(second.subcode > first.subcode);
  for (const auto& f : c.skipped) CHECK(f.header.device_name != "DISPLACEMENT");  // no stale result
  d.pipeline().register_gate.open();
  send_acquisition(c, {5, 0, 0}, {0, 0, 0});
  CHECK(first_vector(receive_results(c).displacement)[0] == Approx(5.0f));
}

TEST_CASE("a job that overruns the registration timeout is reported TimedOut", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path(), [](DaemonOptions& o) { o.service.register_timeout = std::chrono::milliseconds(100); });
  Client c(d.port());
  upload_and_build(c, "case1");
  d.pipeline().register_gate.close();
  send_acquisition(c, {1, 0, 0}, {0, 0, 0});
  const protocol::Status s = c.wait_job("TimedOut");
  CHECK(s.code == protocol::status_for(protocol::ErrorKind::kTimeout, "").code);
}

TEST_CASE("several consoles: results go to every session on the case, not to others", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client a(d.port());
  Client b(d.port(), HeaderVersion::kV2);
  Client other(d.port());
  upload_and_build(a, "case1");
  b.command("SelectCase", {{"Case", "case1"}});
  other.command("SelectCase", {{"Case", "case2"}});
  send_acquisition(a, {4, 0, 0}, {0, 0, 0});
  CHECK(first_vector(receive_results(a).displacement)[0] == Approx(4.0f));
  const protocol::Frame field_b = b.receive_from("IMAGE", "DISPLACEMENT");
  CHECK(field_b.header.version == HeaderVersion::kV2);  // each peer in its own version
  CHECK(first_vector(protocol::decode_image(field_b))[0] == Approx(4.0f));
  other.send(protocol::encode_query("GET_STATUS", env("Q")));
  other.receive_from("STATUS", "Q");
  for (const auto& f : other.skipped) CHECK(f.header.device_name != "DISPLACEMENT");
}

TEST_CASE("result IMAGEs say what they are: v2 metadata, and the Done STATUS for every peer", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client v1(d.port());
  Client v2(d.port(), HeaderVersion::kV2);
  upload_and_build(v1, "case1");
  v2.command("SelectCase", {{"Case", "case1"}});
  send_acquisition(v1, {4, 0, 0}, {0, 0, 0});
  const protocol::Frame field = v2.receive_from("IMAGE", "DISPLACEMENT");
  std::map<std::string, std::string> meta;
  for (const auto& m : field.metadata) meta[m.key] = m.value;
  CHECK(meta["Kind"] == "forward_displacement");
  CHECK(meta["Units"] == "mm");
  CHECK(meta["ComponentFrame"] == "RAS");
  CHECK(meta["SolveStatus"] == "converged");
  CHECK(meta.count("Warnings") == 1);
  CHECK(meta["Warnings"].empty());
  const protocol::Frame warped = v2.receive_from("IMAGE", "WARPED_MRI");
  CHECK_FALSE(warped.metadata.empty());
  const json done = json::parse(v1.wait_job("Done").message);
  CHECK(done["results"]["DISPLACEMENT"]["ComponentFrame"] == "RAS");
  CHECK(done["results"]["DISPLACEMENT"]["Units"] == "mm");
  CHECK(done["results"]["WARPED_MRI"]["SolveStatus"] == "converged");

  // A converged result the pipeline has doubts about says so beside its status.
  d.pipeline().warnings = {"the probe footprint lies 4 mm outside the preop brain surface", "only 5 US vessel points"};
  send_acquisition(v1, {5, 0, 0}, {0, 0, 0});
  std::map<std::string, std::string> doubted;
  for (const auto& m : v2.receive_from("IMAGE", "DISPLACEMENT").metadata) doubted[m.key] = m.value;
  CHECK(doubted["SolveStatus"] == "converged");
  CHECK(doubted["Warnings"] == "the probe footprint lies 4 mm outside the preop brain surface; only 5 US vessel points");
  const json done_doubted = json::parse(v1.wait_job("Done").message);
  CHECK(done_doubted["results"]["WARPED_MRI"]["Warnings"] == doubted["Warnings"]);
}

TEST_CASE("TRANSFORM streaming is handled while a registration runs", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client console(d.port());
  Client tracker(d.port());
  upload_and_build(console, "case1");
  d.pipeline().register_gate.close();
  send_acquisition(console, {1, 0, 0}, {0, 0, 0});
  REQUIRE(d.pipeline().register_gate.wait_entered(kWait));
  protocol::Pose pose;
  for (int i = 0; i < 200; ++i) {
    pose.X_ras_device[3] = i;
    tracker.send(protocol::encode_transform(pose, env("Tracker")));
  }
  tracker.send(protocol::encode_query("GET_STATUS", env("Q")));
  const json st = json::parse(protocol::decode_status(tracker.receive_from("STATUS", "Q")).message);
  CHECK(st["transforms_received"] == 200);
  CHECK(st["jobs"][0]["state"] == "Running");
  d.pipeline().register_gate.open();
  receive_results(console);
}

TEST_CASE("a model is prepared for registration when its build ends and when its case is selected", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client a(d.port());
  upload_and_build(a, "case1");
  upload_and_build(a, "case2");
  REQUIRE(d.daemon().service().wait_idle(kWait));
  CHECK(d.pipeline().prepares == 2);
  a.command("SelectCase", {{"Case", "case1"}});
  REQUIRE(d.daemon().service().wait_idle(kWait));
  CHECK(d.pipeline().prepares == 3);
  // Preparing is internal: no job STATUS reached the console since its SelectCase reply.
  a.send(protocol::encode_query("GET_STATUS", env("Q")));
  a.receive_from("STATUS", "Q");
  for (const auto& f : a.skipped) CHECK(f.header.device_name != "JOB");
  a.command("SelectCase", {{"Case", "case1"}});  // already active: nothing to prepare
  REQUIRE(d.daemon().service().wait_idle(kWait));
  CHECK(d.pipeline().prepares == 3);
}

TEST_CASE("cases and their models survive a daemon restart", "[daemon]") {
  TempDir store("daemon");
  {
    DaemonFixture d(store.path());
    Client c(d.port());
    upload_and_build(c, "case1");
    c.command("SetParameters", {{"constraints.outlier_threshold_mm", "3.0"}});
  }
  DaemonFixture d(store.path());
  Client c(d.port());
  const auto select = c.command("SelectCase", {{"Case", "case1"}});
  CHECK(select.attribute("HasModel") == "true");
  CHECK(std::stod(*c.command("GetParameters").attribute("constraints.outlier_threshold_mm")) == 3.0);
  send_acquisition(c, {1, 0, 0}, {0, 0, 0});
  CHECK(first_vector(receive_results(c).displacement)[0] == Approx(2.0f));
}

TEST_CASE("a second build of the same case replaces the model atomically", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  const std::uint64_t before = std::filesystem::file_size(store.path() / "cases/case1/model.bundle");
  // Upload a larger MRI (and labels) and rebuild: the model grows, nothing else is left.
  upload_larger_preop(c);
  c.command("BuildModel");
  c.wait_job("Done");
  CHECK(std::filesystem::file_size(store.path() / "cases/case1/model.bundle") > before);
  check_no_leftovers(store.path() / "cases/case1");
}

TEST_CASE("a cancelled build leaves the previous model untouched", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  const auto path = store.path() / "cases/case1/model.bundle";
  const auto before = std::filesystem::file_size(path);
  upload_larger_preop(c);
  d.pipeline().build_gate.close();
  c.command("BuildModel");
  REQUIRE(d.pipeline().build_gate.wait_entered(kWait));
  c.command("Cancel");
  c.wait_job("Cancelled");
  CHECK(std::filesystem::file_size(path) == before);
  check_no_leftovers(store.path() / "cases/case1");
}

TEST_CASE("stopping the daemon cancels running jobs with ShuttingDown and closes sessions", "[daemon]") {
  TempDir store("daemon");
  DaemonFixture d(store.path());
  Client c(d.port());
  upload_and_build(c, "case1");
  d.pipeline().register_gate.close();
  send_acquisition(c, {1, 0, 0}, {0, 0, 0});
  REQUIRE(d.pipeline().register_gate.wait_entered(kWait));
  d.daemon().request_stop();
  const protocol::Status s = c.wait_job("Cancelled");
  CHECK(s.code == protocol::status_for(protocol::ErrorKind::kShuttingDown, "").code);
  CHECK(c.closed_by_peer());
  d.stop();
}
