// Test support for the daemon tests: a daemon on a free loopback port in a thread, a
// blocking OpenIGTLink client with deadlines, small test volumes and the upload sequences
// of server/README.md. Every wait has a generous deadline (a loaded 2-core machine must not
// fail a test) and returns as soon as its condition holds (no fixed sleeps).
#pragma once

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "protocol/command_codec.h"
#include "protocol/frame_reader.h"
#include "protocol/image_volume.h"
#include "protocol/status_codec.h"
#include "protocol/tcp_socket.h"
#include "server/daemon.h"
#include "tests/server/fake_pipeline.h"
#include "tests/support/child_process.h"

namespace brainshift::server::testing {

using namespace std::chrono_literals;

inline constexpr std::chrono::milliseconds kWait{20000};  // generous deadline for one answer

// A fresh empty directory under the system temp dir, removed on destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& tag);
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

// ChildProcess: tests/support/child_process.h.
using brainshift::testing::ChildProcess;

// Waits until `path` exists and holds a port number (written by serve --port-file).
std::uint16_t wait_port_file(const std::filesystem::path& path, std::chrono::milliseconds timeout = kWait);

// A Daemon with a FakePipeline on 127.0.0.1, port 0, running in its own thread.
class DaemonFixture {
 public:
  explicit DaemonFixture(const std::filesystem::path& store, std::function<void(DaemonOptions&)> tweak = {});
  ~DaemonFixture();
  std::uint16_t port() const { return daemon_->port(); }
  Daemon& daemon() { return *daemon_; }
  FakePipeline& pipeline() { return pipeline_; }
  void stop();  // request_stop + join (idempotent)

 private:
  FakePipeline pipeline_;
  std::unique_ptr<Daemon> daemon_;
  std::thread thread_;
};

// A client speaking header v1 (or v2) to the daemon.
class Client {
 public:
  explicit Client(std::uint16_t port, protocol::HeaderVersion version = protocol::HeaderVersion::kV1);
  protocol::HeaderVersion version() const { return version_; }
  protocol::TcpStream& stream() { return stream_; }

  void send(const protocol::WireMessage& message);
  void send_bytes(std::span<const std::byte> bytes);
  // The next message; throws if none comes within `timeout` or the daemon closed.
  protocol::Frame receive(std::chrono::milliseconds timeout = kWait);
  // Reads until a frame matches; throws on timeout. Frames read on the way are kept in
  // `skipped` (cleared by each call).
  protocol::Frame receive_until(const std::function<bool(const protocol::Frame&)>& match,
                                std::chrono::milliseconds timeout = kWait);
  protocol::Frame receive_from(const std::string& type, const std::string& device,
                               std::chrono::milliseconds timeout = kWait);
  // True if the daemon closes the connection within `timeout` (frames before are skipped).
  bool closed_by_peer(std::chrono::milliseconds timeout = kWait);

  // COMMAND "<Command Name=... attrs/>" (or legacy STRING CMD_<id>), waits for the reply.
  protocol::XmlElement command(const std::string& name,
                               const std::vector<std::pair<std::string, std::string>>& attributes = {},
                               bool legacy = false);
  // Sends a command, returns its id/device without waiting.
  std::string send_command(const std::string& name,
                           const std::vector<std::pair<std::string, std::string>>& attributes = {},
                           bool legacy = false);
  protocol::XmlElement wait_reply(const std::string& request_device);

  // STATUS "JOB" with the given state (Queued, Running, Done, Failed, ...) of any job.
  protocol::Status wait_job(const std::string& state, std::chrono::milliseconds timeout = kWait);

  void send_image(const std::string& device, const protocol::ImageVolume& image, std::uint64_t timestamp = 0);
  // Sends the image and waits for its STATUS answer.
  protocol::Status upload_image(const std::string& device, const protocol::ImageVolume& image);

  std::vector<protocol::Frame> skipped;

 private:
  protocol::Envelope envelope(const std::string& device, std::uint64_t timestamp = 0) const;
  protocol::TcpStream stream_;
  protocol::FrameReader reader_;
  protocol::HeaderVersion version_;
  int next_command_ = 1;
};

// A float32 n^3 volume, 2 mm voxels, origin `origin_ras`, voxel value i + j + k.
protocol::ImageVolume test_volume(int n, std::array<double, 3> origin_ras);
// The same grid with uint8 labels: 1 everywhere, 2 in the centre voxel.
protocol::ImageVolume test_labels(int n, std::array<double, 3> origin_ras);

// SelectCase + MRI + LABELS + MRA uploads (n^3 voxels) + BuildModel, waits for the build's Done.
void upload_and_build(Client& client, const std::string& case_id, int n = 8);
// US_DOPPLER then US_BMODE (the pair starts a registration); returns after both are sent.
void send_acquisition(Client& client, std::array<double, 3> doppler_origin, std::array<double, 3> bmode_origin,
                      std::uint64_t timestamp = 0);

// Result frames DISPLACEMENT .. PROVENANCE of one registration, waited for in order.
struct Results {
  protocol::ImageVolume displacement;
  protocol::ImageVolume warped;
  std::string provenance;
};
Results receive_results(Client& client);
std::array<float, 3> first_vector(const protocol::ImageVolume& field);

}  // namespace brainshift::server::testing
