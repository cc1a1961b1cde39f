// The daemon with third-party peers: the reference programs of Debian's openigtlink-examples
// (library 1.11, header v1) as clients of a daemon running the FakePipeline, over 127.0.0.1.
//   ImagerClient pushes IMAGE (made the Doppler half of an acquisition by SetDeviceRole),
//   ReceiveClient receives the results and job STATUS (its CRC check must pass),
//   TrackerClient streams TRANSFORM while a registration runs.
// main() builds the three programs from /usr/share/doc/openigtlink-examples/examples into the
// build tree (cached after the first run) and exits 77 (ctest: skipped) only when those
// sources are not installed (Debian package openigtlink-examples); a failing build fails.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <csignal>
#include <nlohmann/json.hpp>

#include "protocol/query_codec.h"
#include "tests/server/test_support.h"
#include "tests/support/openigtlink_examples.h"

using namespace brainshift;
using namespace brainshift::server;
using namespace brainshift::server::testing;
namespace fs = std::filesystem;

namespace {

const fs::path kExamples = BRAINSHIFT_IGTL_EXAMPLES_DIR;
const fs::path kBuild = BRAINSHIFT_INTEROP_BUILD_DIR;

std::string program(const std::string& name) { return (kBuild / "bin" / name).string(); }

nlohmann::json daemon_status(Client& c, const std::string& device) {
  c.send(protocol::encode_query("GET_STATUS", protocol::Envelope{protocol::HeaderVersion::kV1, device, 0, 0, {}}));
  return nlohmann::json::parse(protocol::decode_status(c.receive_from("STATUS", device)).message);
}

// Waits until `done` holds for the daemon's status JSON.
nlohmann::json wait_status(Client& c, const std::function<bool(const nlohmann::json&)>& done) {
  const auto deadline = std::chrono::steady_clock::now() + kWait;
  for (int n = 0;; ++n) {
    nlohmann::json j = daemon_status(c, "POLL" + std::to_string(n));
    if (done(j) || std::chrono::steady_clock::now() > deadline) return j;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace

TEST_CASE("ImagerClient's IMAGE completes an acquisition, ReceiveClient reads the results", "[interop]") {
  TempDir dir("interop");
  DaemonFixture d(dir.path() / "store");
  Client console(d.port());
  upload_and_build(console, "case1");
  REQUIRE(console.command("SetDeviceRole", {{"Device", "ImagerClient"}, {"Role", "US_DOPPLER"}}).attribute("Status") ==
          "SUCCESS");
  ChildProcess receiver({program("ReceiveClient"), "127.0.0.1", std::to_string(d.port())}, dir.path() / "receive.log");
  wait_status(console, [](const nlohmann::json& j) { return j["sessions"] == 2; });
  console.send_image("US_BMODE", test_volume(6, {0, 0, 0}));  // waits for its Doppler half
  console.receive_from("STATUS", "US_BMODE");
  ChildProcess imager({program("ImagerClient"), "127.0.0.1", std::to_string(d.port()), "20",
                       (kExamples / "Imager" / "img").string()},
                      dir.path() / "imager.log");
  const protocol::Status done = console.wait_job("Done");
  CHECK(nlohmann::json::parse(done.message)["kind"] == "register");
  imager.signal(SIGKILL);
  d.stop();  // ReceiveClient exits when the daemon closes its connection
  REQUIRE(receiver.wait_exit(kWait));
  const std::string out = receiver.log_text();
  CAPTURE(out);
  // ReceiveClient prints an IMAGE's fields only if the library's CRC check passed.
  CHECK_THAT(out, Catch::Contains("Device Name           : DISPLACEMENT"));
  CHECK_THAT(out, Catch::Contains("Device Name           : WARPED_MRI"));
  CHECK_THAT(out, Catch::Contains("Dimensions            : (8, 8, 8)"));
  CHECK_THAT(out, Catch::Contains("Receiving : POLYDATA"));
  CHECK_THAT(out, Catch::Contains("Receiving STRING data type."));
  CHECK_THAT(out, Catch::Contains("Receiving STATUS data type."));
  CHECK_THAT(out, Catch::Contains("Error Name: Done"));
}

TEST_CASE("TrackerClient streams TRANSFORM while a registration runs, an IMAGE takes its pose", "[interop]") {
  TempDir dir("interop");
  DaemonFixture d(dir.path() / "store");
  Client console(d.port());
  upload_and_build(console, "case1");
  d.pipeline().register_gate.close();
  send_acquisition(console, {1, 0, 0}, {0, 0, 0});
  REQUIRE(d.pipeline().register_gate.wait_entered(kWait));
  ChildProcess tracker({program("TrackerClient"), "127.0.0.1", std::to_string(d.port()), "100"},
                       dir.path() / "tracker.log");
  const nlohmann::json st =
      wait_status(console, [](const nlohmann::json& j) { return j["transforms_received"].get<int>() >= 20; });
  CHECK(st["transforms_received"].get<int>() >= 20);
  REQUIRE(st["jobs"].size() == 1);
  CHECK(st["jobs"][0]["state"] == "Running");  // the stream was served while the job ran
  d.pipeline().register_gate.open();
  CHECK(first_vector(receive_results(console).displacement)[0] == Approx(1.0f));
  console.wait_job("Done");
  // A Doppler volume posed by the tracker's latest TRANSFORM.
  console.send_image("US_DOPPLER:Tracker", test_volume(6, {0, 0, 0}));
  console.send_image("US_BMODE", test_volume(6, {0, 0, 0}));
  CHECK(console.wait_job("Done").code == 1);
}

int main(int argc, char** argv) {
  const int built = brainshift::testing::build_openigtlink_examples(kExamples, kBuild, BRAINSHIFT_CMAKE_COMMAND,
                                                                   {"ReceiveClient", "TrackerClient", "ImagerClient"});
  return built != 0 ? built : Catch::Session().run(argc, argv);
}
