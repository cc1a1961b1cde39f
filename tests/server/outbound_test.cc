// What the daemon sends to whom, and in which order (server/README.md, "Who receives
// results" and "Order of messages"): results go to the sessions that want them, replies go
// ahead of queued bulk results, and a peer that does not read keeps its connection and the
// newest result set.
//
// The MRI here is 128^3 voxels, so one DISPLACEMENT is 25 MB: more than loopback socket
// buffers hold for a peer that does not read (the receive buffer grows only as the peer
// reads), so the daemon's writer for such a peer is blocked inside the first result.
#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

#include <optional>

#include "protocol/image_codec.h"
#include "protocol/query_codec.h"
#include "protocol/transform_codec.h"
#include "tests/server/test_support.h"

using namespace brainshift;
using namespace brainshift::server;
using namespace brainshift::server::testing;
using json = nlohmann::json;

namespace {

constexpr int kLargeGrid = 128;

protocol::Envelope env(const std::string& device) { return protocol::Envelope{protocol::HeaderVersion::kV1, device, 0, 0, {}}; }

bool is_job_status(const protocol::Frame& f) { return f.header.type == "STATUS" && f.header.device_name == "JOB"; }

// The x component of the displacement each of three acquisitions gives (doppler origins 1, 2, 3).
std::vector<float> three_registrations(Client& console) {
  std::vector<float> u_x;
  for (int k = 1; k <= 3; ++k) {
    send_acquisition(console, {static_cast<double>(k), 0, 0}, {0, 0, 0});
    u_x.push_back(first_vector(receive_results(console).displacement)[0]);
    console.wait_job("Done");
  }
  return u_x;
}

// A console that built case1 on the large grid, then a viewer that selected it.
struct ViewerScene {
  ViewerScene() {
    upload_and_build(console, "case1", kLargeGrid);
    viewer.emplace(daemon.port());
    viewer->command("SelectCase", {{"Case", "case1"}});
  }
  TempDir store{"outbound"};
  DaemonFixture daemon{store.path()};
  Client console{daemon.port()};
  std::optional<Client> viewer;
};

}  // namespace

TEST_CASE("sessions that sent data receive no results unless they select or subscribe, pure listeners do",
          "[outbound]") {
  TempDir store("outbound");
  DaemonFixture d(store.path());
  Client console(d.port());
  Client listener(d.port());    // never sends data, never selects: the active case's results
  Client tracker(d.port());     // sends TRANSFORM: replies only
  Client subscriber(d.port());  // sends TRANSFORM, then subscribes
  upload_and_build(console, "case1");
  tracker.send(protocol::encode_transform(protocol::Pose{}, env("Tracker")));
  subscriber.send(protocol::encode_transform(protocol::Pose{}, env("Stylus")));
  const auto sub = subscriber.command("Subscribe", {{"Case", "case1"}});
  CHECK(sub.attribute("Status") == "SUCCESS");
  CHECK(sub.attribute("Subscriptions") == "case1");

  send_acquisition(console, {4, 0, 0}, {0, 0, 0});
  CHECK(first_vector(receive_results(console).displacement)[0] == Approx(4.0f));
  CHECK(first_vector(receive_results(listener).displacement)[0] == Approx(4.0f));
  CHECK(first_vector(receive_results(subscriber).displacement)[0] == Approx(4.0f));
  console.wait_job("Done");

  tracker.send(protocol::encode_query("GET_STATUS", env("Q")));
  tracker.receive_from("STATUS", "Q");
  for (const auto& f : tracker.skipped) CHECK(f.header.type != "IMAGE");

  CHECK(subscriber.command("Unsubscribe", {{"Case", "case1"}}).attribute("Subscriptions") == "");
  send_acquisition(console, {5, 0, 0}, {0, 0, 0});
  receive_results(console);
  console.wait_job("Done");
  subscriber.send(protocol::encode_query("GET_STATUS", env("Q")));
  subscriber.receive_from("STATUS", "Q");
  for (const auto& f : subscriber.skipped) CHECK(f.header.type != "IMAGE");
}

TEST_CASE("a viewer that does not read keeps its connection and the newest result set, told what was dropped",
          "[outbound]") {
  ViewerScene scene;
  Client& console = scene.console;
  Client& viewer = *scene.viewer;

  const std::vector<float> sent = three_registrations(console);  // the viewer reads nothing meanwhile
  REQUIRE(sent.size() == 3);

  // The first set had begun when the others came: it arrives whole. The second, never begun,
  // gave way to the third; a STATUS "Dropped" says so before the third arrives.
  std::vector<float> received;
  received.push_back(first_vector(receive_results(viewer).displacement)[0]);
  const protocol::Frame notice = viewer.receive_until([](const protocol::Frame& f) {
    return f.header.type == "STATUS" && protocol::decode_status(f).error_name == "Dropped";
  });
  CHECK_THAT(protocol::decode_status(notice).message, Catch::Contains("1 whole result set(s)"));
  for (const auto& f : viewer.skipped) CHECK(f.header.type != "IMAGE");
  received.push_back(first_vector(receive_results(viewer).displacement)[0]);
  CHECK(received == std::vector<float>{sent[0], sent[2]});

  // Still connected and served.
  CHECK(viewer.command("GetStatus").attribute("Status") == "SUCCESS");
}

TEST_CASE("a viewer that does not read does not hold back the results of the sessions that do", "[outbound]") {
  // Bulk messages take turns (server/send_gate.h); the stalled viewer's writer is inside its
  // first DISPLACEMENT, which its peer never takes, so it must give its turn back.
  ViewerScene scene;
  Client reader(scene.daemon.port());
  reader.command("SelectCase", {{"Case", "case1"}});
  for (int k = 1; k <= 3; ++k) {
    send_acquisition(scene.console, {static_cast<double>(k), 0, 0}, {0, 0, 0});
    CHECK(first_vector(receive_results(scene.console).displacement)[0] == Approx(k));
    CHECK(first_vector(receive_results(reader).displacement)[0] == Approx(k));
    scene.console.wait_job("Done");
  }
}

TEST_CASE("a reply to GET_STATUS is not queued behind bulk results", "[outbound]") {
  ViewerScene scene;
  Client& console = scene.console;
  Client& viewer = *scene.viewer;
  send_acquisition(console, {1, 0, 0}, {0, 0, 0});
  receive_results(console);
  console.wait_job("Done");  // the viewer's writer is now inside its 25 MB DISPLACEMENT

  viewer.send(protocol::encode_query("GET_STATUS", env("Q")));
  viewer.receive_from("STATUS", "Q");
  // Before the reply: the job's early STATUS and the message that was being sent, nothing after it.
  std::vector<std::string> results_before;
  for (const auto& f : viewer.skipped) {
    if (!is_job_status(f)) results_before.push_back(f.header.device_name);
  }
  CHECK(results_before == std::vector<std::string>{"DISPLACEMENT"});
  // The rest of the set follows, in order.
  viewer.receive_from("IMAGE", "WARPED_MRI");
  viewer.receive_from("STRING", "PROVENANCE");
}
