// Interop with the reference programs of Debian's openigtlink-examples (DESIGN.md §9), over
// 127.0.0.1 only: our encoder into their receivers (ReceiveClient), their senders into our
// decoder (TrackerClient, ImagerClient), and a round trip through StringEchoServer.
// main() builds the four programs from /usr/share/doc/openigtlink-examples/examples into the
// build tree (about 20 s the first time, cached after) and exits 77 (ctest: skipped) only
// when those sources are not installed; a failing build is a failure. Every child process is
// started here, waited for with a deadline and killed by its pid if it overstays.
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "protocol/frame_io.h"
#include "protocol/image_codec.h"
#include "protocol/status_codec.h"
#include "protocol/string_codec.h"
#include "protocol/transform_codec.h"
#include "tests/support/child_process.h"
#include "tests/support/openigtlink_examples.h"


using namespace brainshift::protocol;
using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

const fs::path kExamples = BRAINSHIFT_IGTL_EXAMPLES_DIR;
const fs::path kBuild = BRAINSHIFT_INTEROP_BUILD_DIR;

// A child process with stdout and stderr captured in a file.
using brainshift::testing::ChildProcess;

std::string program(const std::string& name) { return (kBuild / "bin" / name).string(); }

fs::path log_path(const std::string& name) { return kBuild / (name + ".log"); }

std::uint16_t free_port() {
  TcpListener l;
  return l.port();
}

}  // namespace

TEST_CASE("ReceiveClient (library 1.11) reads our TRANSFORM, IMAGE, STATUS and STRING", "[interop]") {
  TcpListener listener;
  ChildProcess client({program("ReceiveClient"), "127.0.0.1", std::to_string(listener.port())}, log_path("ReceiveClient"));
  TcpStream peer = listener.accept(5000ms);
  const Envelope env{HeaderVersion::kV1, "Brainshift", timestamp_from_ns(1'500'000'000), 0, {}};
  Pose pose;
  pose.X_ras_device = {0, -1, 0, 12.5, 1, 0, 0, -7.25, 0, 0, 1, 3, 0, 0, 0, 1};
  send_message(peer, encode_transform(pose, env), 2000ms);
  ImageVolume v;
  v.dims_ijk = {17, 9, 5};
  v.scalar_type = ScalarType::kInt16;
  v.X_ras_ijk = {0.5, 0, 0, 0, 0, 0.75, 0, 0, 0, 0, 2, 0, 0, 0, 0, 1};
  v.voxels.resize(v.voxel_bytes(), std::byte{1});
  send_message(peer, encode_image(v, env), 2000ms);
  send_message(peer, encode_status(status_for(ErrorKind::kBusy, "registration running"), env), 2000ms);
  send_message(peer, encode_string(Text{3, "hello from brainshift"}, env), 2000ms);
  peer.close();  // ReceiveClient exits when the server closes
  REQUIRE(client.wait_exit(10000ms).has_value());
  const std::string out = client.log_text();
  CAPTURE(out);
  // Each body is printed only if the library's own CRC check passed.
  CHECK_THAT(out, Catch::Contains("Receiving TRANSFORM data type."));
  CHECK_THAT(out, Catch::Contains("12.5") && Catch::Contains("-7.25"));
  CHECK_THAT(out, Catch::Contains("Device Name           : Brainshift"));
  CHECK_THAT(out, Catch::Contains("Scalar Type           : 4"));
  CHECK_THAT(out, Catch::Contains("Dimensions            : (17, 9, 5)"));
  CHECK_THAT(out, Catch::Contains("Spacing               : (0.5, 0.75, 2)"));
  CHECK_THAT(out, Catch::Contains(" Code      : 6"));
  CHECK_THAT(out, Catch::Contains(" Error Name: Busy"));
  CHECK_THAT(out, Catch::Contains(" Status    : registration running"));
  CHECK_THAT(out, Catch::Contains("String: hello from brainshift"));
  CHECK_THAT(out, Catch::Contains("Time stamp: 1.5"));
}

TEST_CASE("TrackerClient's TRANSFORM stream decodes into rigid poses", "[interop]") {
  TcpListener listener;
  ChildProcess tracker({program("TrackerClient"), "127.0.0.1", std::to_string(listener.port()), "100"}, log_path("TrackerClient"));
  TcpStream peer = listener.accept(5000ms);
  FrameReader reader;
  for (int i = 0; i < 5; ++i) {
    auto f = receive_frame(peer, reader, ReadTimeouts{3000ms, 5000ms});
    REQUIRE(f);
    CHECK(f->header.version == HeaderVersion::kV1);
    CHECK(f->header.type == "TRANSFORM");
    CHECK(f->header.device_name == "Tracker");
    const Pose p = decode_transform(*f);
    // The rotation block is orthonormal to float precision: columns of unit length.
    for (int c = 0; c < 3; ++c) {
      const double n = std::sqrt(p.X_ras_device[c] * p.X_ras_device[c] + p.X_ras_device[4 + c] * p.X_ras_device[4 + c] +
                                 p.X_ras_device[8 + c] * p.X_ras_device[8 + c]);
      CHECK(n == Approx(1.0).margin(1e-5));
    }
  }
}

TEST_CASE("ImagerClient's IMAGE messages decode with their geometry", "[interop]") {
  TcpListener listener;
  ChildProcess imager({program("ImagerClient"), "127.0.0.1", std::to_string(listener.port()), "20",
                (kExamples / "Imager" / "img").string()},
               log_path("ImagerClient"));
  TcpStream peer = listener.accept(5000ms);
  FrameReader reader;
  for (int i = 0; i < 2; ++i) {
    auto f = receive_frame(peer, reader, ReadTimeouts{3000ms, 5000ms});
    REQUIRE(f);
    CHECK(f->header.device_name == "ImagerClient");
    const ImageVolume v = decode_image(*f);
    CHECK(v.dims_ijk == std::array<std::int64_t, 3>{256, 256, 1});
    CHECK(v.scalar_type == ScalarType::kUint8);
    CHECK(v.components == 1);
    CHECK(v.spacing_mm() == std::array<double, 3>{1, 1, 5});
    // Its matrix flips the j axis: X_ras_ijk column j is (0, -1, 0) mm; centre at RAS 0,
    // so voxel 0 lies at (-127.5, +127.5, 0).
    CHECK(v.X_ras_ijk[5] == -1);
    CHECK(v.X_ras_ijk[3] == -127.5);
    CHECK(v.X_ras_ijk[7] == 127.5);
    CHECK(v.voxels.size() == 256u * 256u);
  }
}

TEST_CASE("StringEchoServer echoes our STRING and we read its answer", "[interop]") {
  const std::uint16_t port = free_port();
  ChildProcess server({program("StringEchoServer"), std::to_string(port)}, log_path("StringEchoServer"));
  TcpStream s;
  for (int attempt = 0; attempt < 50 && !s.is_open(); ++attempt) {
    try {
      s = TcpStream::connect("127.0.0.1", port, 500ms);
    } catch (const ProtocolError&) {
      std::this_thread::sleep_for(100ms);
    }
  }
  REQUIRE(s.is_open());
  send_message(s, encode_string(Text{3, "<Command Name=\"Ping\" />"}, Envelope{HeaderVersion::kV1, "CMD_1", 0, 0, {}}), 2000ms);
  FrameReader reader;
  auto f = receive_frame(s, reader, ReadTimeouts{3000ms, 5000ms});
  REQUIRE(f);
  CHECK(f->header.device_name == "StringEchoServer");
  CHECK(decode_string(*f).text == "<Command Name=\"Ping\" />");
}

int main(int argc, char** argv) {
  const int built = brainshift::testing::build_openigtlink_examples(
      kExamples, kBuild, BRAINSHIFT_CMAKE_COMMAND, {"ReceiveClient", "TrackerClient", "ImagerClient", "StringEchoServer"});
  return built != 0 ? built : Catch::Session().run(argc, argv);
}
