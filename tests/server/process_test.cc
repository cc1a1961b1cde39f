// The daemon as a process (brainshift_fake serve = `brainshift serve` with the FakePipeline):
// SIGTERM shuts down cleanly, SIGKILL during an upload or a build leaves the previous model
// intact, send-only peers (a tracker, a US source) stream through registrations, the first
// registration after a restart loads nothing, and a recorded session replayed against a daemon or --offline gives the same
// result files, byte for byte, as the live session.
#include <catch2/catch.hpp>

#include <atomic>
#include <csignal>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "protocol/image_codec.h"
#include "protocol/recording_reader.h"
#include "protocol/query_codec.h"
#include "protocol/transform_codec.h"
#include "tests/server/test_support.h"

using namespace brainshift;
using namespace brainshift::server;
using namespace brainshift::server::testing;
namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

const std::string kFake = BRAINSHIFT_FAKE_BINARY;

std::string file_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// `brainshift_fake serve` on a free port with the given store and extra flags.
struct Served {
  Served(const TempDir& dir, const fs::path& store, std::vector<std::string> extra = {}, const std::string& tag = "serve")
      : port_file(dir.path() / (tag + ".port")) {
    fs::remove(port_file);
    std::vector<std::string> argv = {kFake, "serve", "--port", "0", "--store", store.string(), "--port-file",
                                     port_file.string(), "--stall-timeout-s", "5"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    child = std::make_unique<ChildProcess>(argv, dir.path() / (tag + ".log"));
    port = wait_port_file(port_file);
  }
  fs::path port_file;
  std::unique_ptr<ChildProcess> child;
  std::uint16_t port = 0;
};

// Every result message under the job_* folders of `dir` (relative path -> content);
// job.json is left out (it holds timings).
std::map<std::string, std::string> result_files(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (const auto& job : fs::directory_iterator(dir)) {
    if (!job.is_directory() || !job.path().filename().string().starts_with("job_")) continue;
    for (const auto& e : fs::directory_iterator(job.path())) {
      if (e.path().extension() == ".igtl") out[fs::relative(e.path(), dir).string()] = file_text(e.path());
    }
  }
  return out;
}

std::string raw_bytes(const protocol::Frame& f) {
  std::string s(reinterpret_cast<const char*>(f.raw_header.data()), f.raw_header.size());
  s.append(reinterpret_cast<const char*>(f.body.data()), f.body.size());
  return s;
}

}  // namespace

TEST_CASE("SIGTERM: the running job is cancelled (code 19), the recording is closed, exit 0", "[process]") {
  TempDir dir("process");
  const fs::path recording = dir.path() / "session.igtlrec";
  Served served(dir, dir.path() / "store", {"--record", recording.string(), "--fake-hold-registrations"});
  Client c(served.port);
  upload_and_build(c, "case1");
  send_acquisition(c, {1, 0, 0}, {0, 0, 0});
  c.wait_job("Running");
  served.child->signal(SIGTERM);
  const protocol::Status s = c.wait_job("Cancelled");
  CHECK(s.code == protocol::status_for(protocol::ErrorKind::kShuttingDown, "").code);
  CHECK(c.closed_by_peer());
  const auto code = served.child->wait_exit(kWait);
  REQUIRE(code);
  CHECK(*code == 0);
  CHECK_THAT(served.child->log_text(), Catch::Contains("shut down cleanly"));
  protocol::RecordingReader reader(recording);
  int records = 0;
  while (reader.next()) ++records;
  CHECK_FALSE(reader.torn_tail());
  CHECK(records == 7);  // SelectCase, MRI, LABELS, MRA, BuildModel, US_DOPPLER, US_BMODE
}

TEST_CASE("SIGKILL during a model build: after restart the previous model is intact", "[process]") {
  TempDir dir("process");
  const fs::path store = dir.path() / "store";
  std::string model_before;
  {
    Served served(dir, store, {}, "first");
    Client c(served.port);
    upload_and_build(c, "case1");
    model_before = file_text(store / "cases/case1/model.bundle");
  }
  {
    Served served(dir, store, {"--fake-hold-builds"}, "second");
    Client c(served.port);
    c.command("SelectCase", {{"Case", "case1"}});
    CHECK(c.upload_image("MRI", test_volume(10, {-8, -8, -8})).code == 1);
    CHECK(c.upload_image("LABELS", test_labels(10, {-8, -8, -8})).code == 1);
    c.command("BuildModel");
    c.receive_until([](const protocol::Frame& f) {
      return f.header.device_name == "JOB" && protocol::decode_status(f).message.find("compliance") != std::string::npos;
    });
    // Half of the new bundle is on disk, in a temporary file beside the model.
    int temporaries = 0;
    for (const auto& e : fs::directory_iterator(store / "cases/case1")) temporaries += e.path().filename().string()[0] == '.';
    CHECK(temporaries == 1);
    served.child->signal(SIGKILL);
    CHECK(served.child->wait_exit(kWait) == 128 + SIGKILL);
  }
  CHECK(file_text(store / "cases/case1/model.bundle") == model_before);
  Served served(dir, store, {}, "third");
  CHECK_THAT(served.child->log_text(), Catch::Contains("removed 1 temporary file"));
  Client c(served.port);
  CHECK(c.command("SelectCase", {{"Case", "case1"}}).attribute("HasModel") == "true");
  send_acquisition(c, {1, 0, 0}, {0, 0, 0});
  CHECK(first_vector(receive_results(c).displacement)[0] == Approx(1.0f));
  for (const auto& e : fs::directory_iterator(store / "cases/case1")) CHECK(e.path().filename().string()[0] != '.');
}

TEST_CASE("after a restart the last active case is active again and its first registration loads nothing",
          "[process]") {
  TempDir dir("process");
  const fs::path store = dir.path() / "store";
  {
    Served first(dir, store, {}, "first");
    Client c(first.port);
    upload_and_build(c, "case1");
    first.child->signal(SIGTERM);
    CHECK(first.child->wait_exit(kWait) == 0);
  }
  Served second(dir, store, {}, "second");
  Client us_source(second.port);  // selects nothing: works on the active case
  send_acquisition(us_source, {3, 0, 0}, {0, 0, 0});
  const protocol::Status done = us_source.wait_job("Done");
  const json stages = json::parse(done.message)["stages"];
  std::vector<std::string> names;
  for (const auto& stage : stages) names.push_back(stage["name"]);
  CHECK(names == std::vector<std::string>{"extract_vessels", "solve", "warp", "send_results"});
  CHECK_THAT(second.child->log_text(), Catch::Contains("job 1 (prepare case1) Done"));
}

TEST_CASE("send-only peers, a tracker and a US source, keep streaming through registrations", "[process]") {
  TempDir dir("process");
  Served served(dir, dir.path() / "store");
  Client console(served.port);
  // A 128^3 MRI: each DISPLACEMENT is 25 MB, more than a peer that never reads can buffer.
  upload_and_build(console, "case1", 128);
  // Neither peer reads a byte until the end.
  Client tracker(served.port);
  Client us_source(served.port);
  std::atomic<bool> stop{false};
  int transforms_sent = 0;
  std::thread streaming([&] {
    protocol::Pose pose;
    while (!stop.load()) {
      pose.X_ras_device[3] = transforms_sent;
      tracker.send(protocol::encode_transform(pose, protocol::Envelope{protocol::HeaderVersion::kV1, "ProbeToReference", 0, 0, {}}));
      ++transforms_sent;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  std::vector<float> results;
  for (int k = 1; k <= 3; ++k) {
    send_acquisition(us_source, {static_cast<double>(k), 0, 0}, {0, 0, 0});
    results.push_back(first_vector(receive_results(console).displacement)[0]);
    console.wait_job("Done");
  }
  stop.store(true);
  streaming.join();
  CHECK(results.size() == 3);

  // Every transform arrived (the tracker's sends return once the kernel took the bytes).
  const auto deadline = std::chrono::steady_clock::now() + kWait;
  json status;
  do {
    status = json::parse(console.command("GetStatus").attribute("Message").value_or("{}"));
  } while (status["transforms_received"] != transforms_sent && std::chrono::steady_clock::now() < deadline);
  CHECK(status["transforms_received"] == transforms_sent);

  // Both connections are open, and neither received a result.
  for (Client* peer : {&tracker, &us_source}) {
    peer->send(protocol::encode_query("GET_STATUS", protocol::Envelope{protocol::HeaderVersion::kV1, "Q", 0, 0, {}}));
    peer->receive_from("STATUS", "Q");
    for (const auto& f : peer->skipped) CHECK(f.header.type != "IMAGE");
  }
}

TEST_CASE("SIGKILL during an upload: after restart the previous upload and model are intact", "[process]") {
  TempDir dir("process");
  const fs::path store = dir.path() / "store";
  Served first(dir, store, {}, "first");
  std::string mri_before;
  std::string model_before;
  {
    Client c(first.port);
    upload_and_build(c, "case1");
    mri_before = file_text(store / "cases/case1/preop/MRI.igtl");
    model_before = file_text(store / "cases/case1/model.bundle");
    const auto bytes = protocol::encode_image(test_volume(40, {0, 0, 0}), protocol::Envelope{protocol::HeaderVersion::kV1, "MRI", 0, 0, {}}).flatten();
    c.send_bytes(std::span<const std::byte>(bytes).first(bytes.size() * 2 / 3));
    first.child->signal(SIGKILL);
    CHECK(first.child->wait_exit(kWait) == 128 + SIGKILL);
  }
  CHECK(file_text(store / "cases/case1/preop/MRI.igtl") == mri_before);
  CHECK(file_text(store / "cases/case1/model.bundle") == model_before);
  Served second(dir, store, {}, "second");
  Client c(second.port);
  CHECK(c.command("SelectCase", {{"Case", "case1"}}).attribute("HasModel") == "true");
  send_acquisition(c, {2, 0, 0}, {0, 0, 0});
  CHECK(first_vector(receive_results(c).displacement)[0] == Approx(2.0f));
}

TEST_CASE("a recorded session replayed to a daemon and --offline reproduces the live results", "[process][replay]") {
  TempDir dir("replay");
  const fs::path recording = dir.path() / "session.igtlrec";
  std::map<std::string, std::string> live;  // device -> bytes of the last registration's results
  {
    Served served(dir, dir.path() / "live-store", {"--record", recording.string()}, "live");
    Client c(served.port);
    upload_and_build(c, "case1");
    send_acquisition(c, {3, 0, 0}, {0, 1, 0}, protocol::timestamp_from_ns(1'700'000'000'000'000'000));
    c.wait_job("Done");
    c.command("ContinueFromLast");
    send_acquisition(c, {1, 0, 0}, {0, 0, 0}, protocol::timestamp_from_ns(1'700'000'010'000'000'000));
    c.wait_job("Done");
    for (const auto& f : c.skipped) {
      if (f.header.type == "IMAGE" || f.header.type == "POLYDATA" || f.header.device_name == "PROVENANCE") {
        live[f.header.device_name] = raw_bytes(f);
      }
    }
    served.child->signal(SIGTERM);
    REQUIRE(served.child->wait_exit(kWait) == 0);
  }
  REQUIRE(live.size() == 6);

  Served target(dir, dir.path() / "replay-store", {}, "target");
  ChildProcess online({kFake, "replay", recording.string(), "--to", "127.0.0.1:" + std::to_string(target.port), "--out",
                       (dir.path() / "online").string()},
                      dir.path() / "online.log");
  REQUIRE(online.wait_exit(kWait) == 0);
  ChildProcess offline({kFake, "replay", recording.string(), "--offline", "--out", (dir.path() / "offline").string()},
                       dir.path() / "offline.log");
  REQUIRE(offline.wait_exit(kWait) == 0);
  CHECK_THAT(online.log_text(), Catch::Contains("3 job(s)"));

  const auto a = result_files(dir.path() / "online");
  const auto b = result_files(dir.path() / "offline");
  CHECK(a.size() == 12);  // two registrations, six results each
  CHECK(a == b);
  // The second registration continued from the first, as live: same bytes as live.
  for (const auto& [device, bytes] : live) {
    CAPTURE(device);
    CHECK(a.at("job_003_register_case1/" + device + ".igtl") == bytes);
  }
}

TEST_CASE("replay --set overrides a parameter for the replayed session", "[process][replay]") {
  TempDir dir("replay");
  const fs::path recording = dir.path() / "session.igtlrec";
  {
    Served served(dir, dir.path() / "live-store", {"--record", recording.string()}, "live");
    Client c(served.port);
    upload_and_build(c, "case1");
    send_acquisition(c, {1, 0, 0}, {0, 0, 0});
    c.wait_job("Done");
  }
  ChildProcess replay({kFake, "replay", recording.string(), "--offline", "--out", (dir.path() / "out").string(), "--set",
                       "constraints.outlier_threshold_mm=3"},
                      dir.path() / "replay.log");
  REQUIRE(replay.wait_exit(kWait) == 0);
  const std::string bytes = file_text(dir.path() / "out/job_002_register_case1/DISPLACEMENT.igtl");
  protocol::FrameReader reader;
  reader.feed(std::as_bytes(std::span<const char>(bytes.data(), bytes.size())));
  REQUIRE(reader.has_frame());
  CHECK(first_vector(protocol::decode_image(*reader.take_frame()))[0] == Approx(2.0f));  // s = 3 / 1.5
  ChildProcess bad({kFake, "replay", recording.string(), "--offline", "--out", (dir.path() / "bad").string(), "--set",
                    "solver.nosuch=1"},
                   dir.path() / "bad.log");
  CHECK(bad.wait_exit(kWait) == 1);
  CHECK_THAT(bad.log_text(), Catch::Contains("solver.nosuch"));
}
