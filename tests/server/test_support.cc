#include "tests/server/test_support.h"

#include <atomic>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

#include "protocol/frame_io.h"
#include "protocol/image_codec.h"
#include "protocol/string_codec.h"
#include "protocol/xml_element.h"

namespace brainshift::server::testing {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

TempDir::TempDir(const std::string& tag) {
  static std::atomic<int> counter{0};
  path_ = fs::temp_directory_path() /
          ("brainshift-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  fs::remove_all(path_);
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

std::uint16_t wait_port_file(const fs::path& path, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    std::ifstream in(path);
    int port = 0;
    if (in >> port && port > 0) return static_cast<std::uint16_t>(port);
    std::this_thread::sleep_for(5ms);
  }
  throw std::runtime_error("no port in '" + path.string() + "' within the deadline");
}

DaemonFixture::DaemonFixture(const fs::path& store, std::function<void(DaemonOptions&)> tweak) {
  DaemonOptions options;
  options.port = 0;
  options.service.store_dir = store;
  options.connection.poll_interval = 20ms;
  if (tweak) tweak(options);
  daemon_ = std::make_unique<Daemon>(options, pipeline_, Parameters{});
  thread_ = std::thread([this] { daemon_->run(); });
}

DaemonFixture::~DaemonFixture() {
  pipeline_.build_gate.open();
  pipeline_.register_gate.open();
  stop();
}

void DaemonFixture::stop() {
  if (!thread_.joinable()) return;
  daemon_->request_stop();
  thread_.join();
}

Client::Client(std::uint16_t port, protocol::HeaderVersion version)
    : stream_(protocol::TcpStream::connect("127.0.0.1", port, 5000ms)), version_(version) {}

protocol::Envelope Client::envelope(const std::string& device, std::uint64_t timestamp) const {
  protocol::Envelope env{version_, device, timestamp, 0, {}};
  return env;
}

void Client::send(const protocol::WireMessage& message) { protocol::send_message(stream_, message, kWait); }

void Client::send_bytes(std::span<const std::byte> bytes) { stream_.write_all({bytes}, kWait); }

protocol::Frame Client::receive(std::chrono::milliseconds timeout) {
  auto f = protocol::receive_frame(stream_, reader_, protocol::ReadTimeouts{timeout, timeout});
  if (!f) throw std::runtime_error("the daemon closed the connection");
  return std::move(*f);
}

protocol::Frame Client::receive_until(const std::function<bool(const protocol::Frame&)>& match,
                                      std::chrono::milliseconds timeout) {
  skipped.clear();
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) throw std::runtime_error("no matching message within the deadline");
    protocol::Frame f = receive(left);
    if (match(f)) return f;
    skipped.push_back(std::move(f));
  }
}

protocol::Frame Client::receive_from(const std::string& type, const std::string& device,
                                     std::chrono::milliseconds timeout) {
  return receive_until(
      [&](const protocol::Frame& f) { return f.header.type == type && f.header.device_name == device; }, timeout);
}

bool Client::closed_by_peer(std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  try {
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) return false;
      auto f = protocol::receive_frame(stream_, reader_, protocol::ReadTimeouts{left, left});
      if (!f) return true;
      skipped.push_back(std::move(*f));
    }
  } catch (const protocol::TimeoutError&) {
    return false;
  } catch (const protocol::ProtocolError&) {
    return true;  // reset by the peer
  }
}

std::string Client::send_command(const std::string& name,
                                 const std::vector<std::pair<std::string, std::string>>& attributes, bool legacy) {
  protocol::XmlElement x;
  x.name = "Command";
  x.attributes.emplace_back("Name", name);
  for (const auto& a : attributes) x.attributes.push_back(a);
  const std::string text = protocol::write_xml_element(x);
  const int id = next_command_++;
  if (legacy) {
    const std::string device = "CMD_" + std::to_string(id);
    send(protocol::encode_string(protocol::Text{3, text}, envelope(device)));
    return device;
  }
  protocol::CommandMessage c;
  c.command_id = static_cast<std::uint32_t>(id);
  c.command_name = name;
  c.text = text;
  send(protocol::encode_command("COMMAND", c, envelope("CONSOLE")));
  return std::to_string(id);
}

protocol::XmlElement Client::wait_reply(const std::string& request) {
  const bool legacy = request.starts_with("CMD_");
  const protocol::Frame f = receive_until([&](const protocol::Frame& g) {
    if (legacy) return g.header.type == "STRING" && g.header.device_name == "ACK_" + request.substr(4);
    return g.header.type == "RTS_COMMAND" && std::to_string(protocol::decode_command(g).command_id) == request;
  });
  const std::string text = legacy ? protocol::decode_string(f).text : protocol::decode_command(f).text;
  return protocol::parse_xml_element(text);
}

protocol::XmlElement Client::command(const std::string& name,
                                     const std::vector<std::pair<std::string, std::string>>& attributes, bool legacy) {
  return wait_reply(send_command(name, attributes, legacy));
}

protocol::Status Client::wait_job(const std::string& state, std::chrono::milliseconds timeout) {
  const protocol::Frame f = receive_until(
      [&](const protocol::Frame& g) {
        return g.header.type == "STATUS" && g.header.device_name == "JOB" && protocol::decode_status(g).error_name == state;
      },
      timeout);
  return protocol::decode_status(f);
}

void Client::send_image(const std::string& device, const protocol::ImageVolume& image, std::uint64_t timestamp) {
  send(protocol::encode_image(image, envelope(device, timestamp)));
}

protocol::Status Client::upload_image(const std::string& device, const protocol::ImageVolume& image) {
  send_image(device, image);
  return protocol::decode_status(receive_from("STATUS", device));
}

protocol::ImageVolume test_volume(int n, std::array<double, 3> origin_ras) {
  protocol::ImageVolume v;
  v.dims_ijk = {n, n, n};
  v.scalar_type = protocol::ScalarType::kFloat32;
  v.X_ras_ijk = {2, 0, 0, origin_ras[0], 0, 2, 0, origin_ras[1], 0, 0, 2, origin_ras[2], 0, 0, 0, 1};
  v.voxels.resize(v.voxel_bytes());
  std::size_t at = 0;
  for (int k = 0; k < n; ++k) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const float value = static_cast<float>(i + j + k);
        std::memcpy(v.voxels.data() + 4 * at++, &value, 4);
      }
    }
  }
  return v;
}

protocol::ImageVolume test_labels(int n, std::array<double, 3> origin_ras) {
  protocol::ImageVolume v = test_volume(n, origin_ras);
  v.scalar_type = protocol::ScalarType::kUint8;
  v.voxels.assign(v.voxel_bytes(), std::byte{1});
  v.voxels[static_cast<std::size_t>(((n / 2) * n + n / 2) * n + n / 2)] = std::byte{2};
  return v;
}

void upload_and_build(Client& client, const std::string& case_id, int n) {
  const auto select = client.command("SelectCase", {{"Case", case_id}});
  if (select.attribute("Status") != "SUCCESS") throw std::runtime_error("SelectCase failed");
  for (const char* device : {"MRI", "LABELS", "MRA"}) {
    const auto image = std::string(device) == "LABELS" ? test_labels(n, {-8, -8, -8}) : test_volume(n, {-8, -8, -8});
    const protocol::Status s = client.upload_image(device, image);
    if (s.code != 1) throw std::runtime_error(std::string("upload of ") + device + " failed: " + s.message);
  }
  const auto build = client.command("BuildModel");
  if (build.attribute("Status") != "SUCCESS") throw std::runtime_error("BuildModel failed: " + *build.attribute("Message"));
  const protocol::Status done = client.wait_job("Done");
  (void)done;
}

void send_acquisition(Client& client, std::array<double, 3> doppler_origin, std::array<double, 3> bmode_origin,
                      std::uint64_t timestamp) {
  client.send_image("US_DOPPLER", test_volume(6, doppler_origin), timestamp);
  client.send_image("US_BMODE", test_volume(6, bmode_origin), timestamp);
}

Results receive_results(Client& client) {
  Results r;
  r.displacement = protocol::decode_image(client.receive_from("IMAGE", "DISPLACEMENT"));
  r.warped = protocol::decode_image(client.receive_from("IMAGE", "WARPED_MRI"));
  client.receive_from("POLYDATA", "SURFACE");
  client.receive_from("POLYDATA", "VESSELS");
  client.receive_from("POLYDATA", "TUMOR");
  r.provenance = protocol::decode_string(client.receive_from("STRING", "PROVENANCE")).text;
  return r;
}

std::array<float, 3> first_vector(const protocol::ImageVolume& field) {
  std::array<float, 3> u{};
  std::memcpy(u.data(), field.voxels.data(), sizeof u);
  return u;
}

}  // namespace brainshift::server::testing
