// Bad input and faults (issue 7, "Bad input and faults"): each gets the documented STATUS
// error or closed connection (server/README.md, "Faults"), and afterwards the daemon still
// serves another client and the stored model is byte for byte what it was.
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>

#include "protocol/byte_order.h"
#include "protocol/crc64.h"
#include "protocol/header.h"
#include "protocol/image_codec.h"
#include "protocol/query_codec.h"
#include "protocol/string_codec.h"
#include "tests/server/test_support.h"

using namespace brainshift;
using namespace brainshift::server;
using namespace brainshift::server::testing;
using brainshift::protocol::ErrorKind;
namespace fs = std::filesystem;

namespace {

std::string file_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::uint16_t code_of(ErrorKind kind) { return protocol::status_for(kind, "").code; }

// A daemon with one built case, a bystander console on it, and short stall limits.
struct Faults {
  TempDir store{"faults"};
  DaemonFixture daemon{store.path(), [](DaemonOptions& o) {
                         o.connection.stall_timeout = std::chrono::milliseconds(300);
                         o.service.max_voxels = 4096;
                       }};
  std::unique_ptr<Client> bystander;
  std::string model_before;

  Faults() {
    bystander = std::make_unique<Client>(daemon.port());
    upload_and_build(*bystander, "case1");
    model_before = file_text(model_path());
  }
  fs::path model_path() const { return store.path() / "cases/case1/model.bundle"; }

  // The daemon answers the bystander and still registers for it; the model is intact.
  void check_unharmed() {
    bystander->send(protocol::encode_query("GET_STATUS", protocol::Envelope{protocol::HeaderVersion::kV1, "ALIVE", 0, 0, {}}));
    CHECK(protocol::decode_status(bystander->receive_from("STATUS", "ALIVE")).code == 1);
    send_acquisition(*bystander, {1, 0, 0}, {0, 0, 0});
    CHECK(first_vector(receive_results(*bystander).displacement)[0] == Approx(1.0f));
    bystander->wait_job("Done");
    CHECK(file_text(model_path()) == model_before);
  }
};

// The daemon's STATUS on a framing error, then its close.
protocol::Status framing_status(Client& c) {
  const protocol::Status s = protocol::decode_status(c.receive_from("STATUS", "BRAINSHIFT"));
  CHECK(c.closed_by_peer());
  return s;
}

protocol::Envelope env(const std::string& device) { return protocol::Envelope{protocol::HeaderVersion::kV1, device, 0, 0, {}}; }

std::vector<std::byte> text_message(const std::string& device, const std::string& text) {
  return protocol::encode_string(protocol::Text{3, text}, env(device)).flatten();
}

}  // namespace

TEST_CASE("malformed header: STATUS InvalidInput naming it, then the connection closes", "[faults]") {
  Faults f;
  Client bad(f.daemon.port());
  std::vector<std::byte> bytes = text_message("X", "hello");
  bytes[1] = std::byte{7};  // header version 7
  bad.send_bytes(bytes);
  const protocol::Status s = framing_status(bad);
  CHECK(s.code == code_of(ErrorKind::kInvalidInput));
  CHECK_THAT(s.message, Catch::Contains("7"));
  f.check_unharmed();
}

TEST_CASE("wrong CRC: STATUS Checksum, then the connection closes", "[faults]") {
  Faults f;
  Client bad(f.daemon.port());
  std::vector<std::byte> bytes = text_message("X", "hello");
  bytes.back() ^= std::byte{0xff};
  bad.send_bytes(bytes);
  CHECK(framing_status(bad).code == code_of(ErrorKind::kChecksum));
  f.check_unharmed();
}

TEST_CASE("unknown message type: STATUS UnknownCommand, the connection stays", "[faults]") {
  Faults f;
  Client odd(f.daemon.port());
  odd.send(protocol::encode_message("FOOBAR", env("ODD"), {}));
  const protocol::Status s = protocol::decode_status(odd.receive_from("STATUS", "ODD"));
  CHECK(s.code == code_of(ErrorKind::kUnknownCommand));
  CHECK_THAT(s.message, Catch::Contains("FOOBAR"));
  odd.send(protocol::encode_query("GET_STATUS", env("STILL")));
  CHECK(protocol::decode_status(odd.receive_from("STATUS", "STILL")).code == 1);
  f.check_unharmed();
}

TEST_CASE("body over the size limit: STATUS TooLarge before any body byte, then close", "[faults]") {
  Faults f;
  Client big(f.daemon.port());
  protocol::Header h;
  h.type = "STRING";
  h.device_name = "BIG";
  h.body_size = 64ull << 20;  // 64 MiB STRING: control messages are limited to 1 MiB
  const protocol::RawHeader raw = protocol::encode_header(h);
  big.send_bytes(raw);
  const protocol::Status s = framing_status(big);
  CHECK(s.code == code_of(ErrorKind::kTooLarge));
  f.check_unharmed();
}

TEST_CASE("a message cut off mid-body: the connection is dropped, nothing is stored", "[faults]") {
  Faults f;
  {
    Client cut(f.daemon.port());
    cut.command("SelectCase", {{"Case", "case1"}});
    const auto bytes = protocol::encode_image(test_volume(8, {-8, -8, -8}), env("MRI")).flatten();
    cut.send_bytes(std::span<const std::byte>(bytes).first(bytes.size() / 2));
  }  // closes inside the message
  f.check_unharmed();
  const auto summary = f.daemon.daemon().service().store().find("case1");
  REQUIRE(summary);
  CHECK(summary->preop == std::vector<std::string>{"LABELS", "MRA", "MRI"});
}

TEST_CASE("a client that stalls mid-message gets STATUS Timeout and is closed", "[faults]") {
  Faults f;
  Client slow(f.daemon.port());
  const auto bytes = text_message("SLOW", std::string(1000, 'x'));
  slow.send_bytes(std::span<const std::byte>(bytes).first(100));  // then nothing
  const protocol::Status s = framing_status(slow);
  CHECK(s.code == code_of(ErrorKind::kTimeout));
  CHECK_THAT(s.message, Catch::Contains("stalled"));
  f.check_unharmed();
}

TEST_CASE("an IMAGE of the wrong type or size is refused with InvalidInput", "[faults]") {
  Faults f;
  Client c(f.daemon.port());
  c.command("SelectCase", {{"Case", "case1"}});
  protocol::ImageVolume vector_mri = test_volume(4, {0, 0, 0});
  vector_mri.components = 3;
  vector_mri.voxels.resize(vector_mri.voxel_bytes());
  const protocol::Status s1 = c.upload_image("MRI", vector_mri);
  CHECK(s1.code == code_of(ErrorKind::kInvalidInput));
  CHECK_THAT(s1.message, Catch::Contains("3 components"));
  const protocol::Status s2 = c.upload_image("LABELS", test_volume(8, {-8, -8, -8}));  // float labels
  CHECK(s2.code == code_of(ErrorKind::kInvalidInput));
  CHECK_THAT(s2.message, Catch::Contains("floating-point"));
  const protocol::Status s3 = c.upload_image("MRI", test_volume(20, {0, 0, 0}));  // 8000 voxels > 4096
  CHECK(s3.code == code_of(ErrorKind::kInvalidInput));
  CHECK_THAT(s3.message, Catch::Contains("8000 voxels"));
  const protocol::Status s4 = c.upload_image("NOT_A_ROLE", test_volume(4, {0, 0, 0}));
  CHECK(s4.code == code_of(ErrorKind::kInvalidInput));
  f.check_unharmed();
  CHECK(protocol::decode_image(*f.daemon.daemon().service().store().load_preop("case1", "MRI")).dims_ijk[0] == 8);
}

TEST_CASE("a US acquisition before any model is refused with NotReady", "[faults]") {
  Faults f;
  Client c(f.daemon.port());
  c.command("SelectCase", {{"Case", "fresh"}});
  c.send_image("US_DOPPLER", test_volume(6, {0, 0, 0}));
  const protocol::Status s = protocol::decode_status(c.receive_from("STATUS", "US_DOPPLER"));
  CHECK(s.code == code_of(ErrorKind::kNotReady));
  CHECK_THAT(s.message, Catch::Contains("no model"));
  const auto reg = c.command("StartRegistration");
  CHECK(reg.attribute("Status") == "FAIL");
  const auto build = c.command("BuildModel");  // nothing uploaded
  CHECK(build.attribute("Status") == "FAIL");
  CHECK_THAT(*build.attribute("Message"), Catch::Contains("needs MRI"));
  f.check_unharmed();
}

TEST_CASE("a case id with path characters is refused and touches no file", "[faults]") {
  Faults f;
  Client c(f.daemon.port());
  for (bool legacy : {false, true}) {
    const auto r = c.command("SelectCase", {{"Case", "../case1"}}, legacy);
    CHECK(r.attribute("Status") == "FAIL");
    CHECK_THAT(*r.attribute("Message"), Catch::Contains("'.' at position 0"));
  }
  CHECK(c.command("BuildModel", {{"Case", "a/b"}}).attribute("Status") == "FAIL");
  CHECK(c.command("SetParameters", {{"Case", ".."}, {"constraints.outlier_threshold_mm", "2"}}).attribute("Status") ==
        "FAIL");
  CHECK_FALSE(fs::exists(f.store.path() / "case1"));
  CHECK_FALSE(fs::exists(f.store.path() / "cases/a"));
  f.check_unharmed();
}

TEST_CASE("a client that disconnects mid-job: the job ends, others are served", "[faults]") {
  Faults f;
  f.daemon.pipeline().register_gate.close();
  {
    Client leaving(f.daemon.port());
    leaving.command("SelectCase", {{"Case", "case1"}});
    send_acquisition(leaving, {7, 0, 0}, {0, 0, 0});
    REQUIRE(f.daemon.pipeline().register_gate.wait_entered(kWait));
  }
  f.daemon.pipeline().register_gate.open();
  // The bystander is on case1 too: it receives the orphaned job's results.
  CHECK(first_vector(receive_results(*f.bystander).displacement)[0] == Approx(7.0f));
  f.bystander->wait_job("Done");
  f.check_unharmed();
}

TEST_CASE("a reconnect storm leaves the daemon serving and no session behind", "[faults]") {
  Faults f;
  for (int i = 0; i < 60; ++i) {
    Client c(f.daemon.port());
    if (i % 3 == 0) c.send(protocol::encode_query("GET_STATUS", env("Q")));
    if (i % 3 == 1) c.send_bytes(std::span<const std::byte>(text_message("X", "abc")).first(30));
  }
  f.check_unharmed();
  // Sessions of the storm close as their readers notice; wait for that (no fixed sleep).
  const auto deadline = std::chrono::steady_clock::now() + kWait;
  while (f.daemon.daemon().service().session_count() > 1 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  CHECK(f.daemon.daemon().service().session_count() == 1);
}

TEST_CASE("a peer that does not take its results fast enough is dropped, others are served", "[faults]") {
  TempDir store("faults");
  DaemonFixture d(store.path(), [](DaemonOptions& o) { o.connection.max_queued_bytes = 5000; });
  Client c(d.port());
  upload_and_build(c, "case1");
  d.pipeline().register_gate.close();
  send_acquisition(c, {1, 0, 0}, {0, 0, 0});
  REQUIRE(d.pipeline().register_gate.wait_entered(kWait));
  d.pipeline().register_gate.open();  // 6 kB of DISPLACEMENT > 5000 queued bytes: dropped
  CHECK(c.closed_by_peer());
  Client other(d.port());
  CHECK(other.command("ListCases").attribute("Cases") == "case1");
}

TEST_CASE("a peer beyond max_connections gets STATUS OutOfResources and is closed", "[faults]") {
  TempDir store("faults");
  DaemonFixture d(store.path(), [](DaemonOptions& o) { o.max_connections = 2; });
  Client a(d.port());
  Client b(d.port());
  a.command("ListCases");
  b.command("ListCases");
  Client c(d.port());
  const protocol::Status s = protocol::decode_status(c.receive_from("STATUS", "BRAINSHIFT"));
  CHECK(s.code == code_of(ErrorKind::kOutOfResources));
  CHECK(c.closed_by_peer());
  CHECK(a.command("ListCases").attribute("Status") == "SUCCESS");
}

TEST_CASE("a peer off the allow-list is closed at once", "[faults]") {
  TempDir store("faults");
  DaemonFixture d(store.path(), [](DaemonOptions& o) { o.allow = {"10.1.2.0/24"}; });
  Client c(d.port());
  CHECK(c.closed_by_peer());
  CHECK(AddressRule::parse("127.0.0.0/8").matches(0x7f000001));
  CHECK_FALSE(AddressRule::parse("10.1.2.0/24").matches(0x7f000001));
  CHECK_THROWS_WITH(AddressRule::parse("10.1.2.0/33"), Catch::Contains("'33'"));
  CHECK_THROWS_WITH(AddressRule::parse("host.example"), Catch::Contains("'host.example'"));
}
