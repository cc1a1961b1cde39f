#include "server/replay.h"

#include <map>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <thread>

#include "protocol/command_codec.h"
#include "protocol/frame_io.h"
#include "protocol/query_codec.h"
#include "protocol/recording_reader.h"
#include "protocol/status_codec.h"
#include "protocol/string_codec.h"
#include "server/device_names.h"

namespace brainshift::server {
namespace {

using Clock = std::chrono::steady_clock;
using protocol::Frame;

std::vector<std::byte> bytes_of(const protocol::WireMessage& m) { return m.flatten(); }

bool is_result_device(const std::string& type, const std::string& device) {
  if (type == "STRING") return device == kProvenance;
  return (type == "IMAGE" || type == "POLYDATA") && device != kProvenance &&
         (is_registration_result(device) || device == kReconBmode || device == kReconDoppler);
}

class Driver {
 public:
  Driver(ReplayTransport& t, ResultWriter& w, const ReplayOptions& o) : transport_(t), writer_(w), options_(o) {}

  void send(std::span<const std::byte> message) {
    transport_.send(message);
    last_sent_ = Clock::now();
  }

  // Sends SYNC_<n> and handles everything that arrives before its answer.
  void sync() {
    const std::string device = "SYNC_" + std::to_string(++syncs_);
    send(bytes_of(protocol::encode_query("GET_STATUS", protocol::Envelope{protocol::HeaderVersion::kV1, device, 0, 0, {}})));
    const auto deadline = Clock::now() + options_.reply_timeout;
    for (;;) {
      auto f = receive_until(deadline, "the answer to " + device);
      if (f.header.type == "STATUS" && f.header.device_name == device) return;
      handle(std::move(f));
    }
  }

  void wait_for_jobs() {
    const auto deadline = Clock::now() + options_.job_timeout;
    while (!pending_.empty()) handle(receive_until(deadline, "job " + std::to_string(pending_.begin()->first)));
  }

  void send_overrides() {
    protocol::XmlElement x;
    x.name = "Command";
    x.attributes.emplace_back("Name", "SetParameters");
    for (const auto& o : options_.overrides) {
      const auto eq = o.find('=');
      if (eq == std::string::npos || eq == 0) throw std::invalid_argument("--set '" + o + "' is not key=value");
      x.attributes.emplace_back(o.substr(0, eq), o.substr(eq + 1));
    }
    const protocol::Envelope env{protocol::HeaderVersion::kV1, "CMD_replay_set", 0, 0, {}};
    send(bytes_of(protocol::encode_string(protocol::Text{3, protocol::write_xml_element(x)}, env)));
  }

  ReplaySummary summary;

 private:
  Frame receive_until(Clock::time_point deadline, const std::string& what) {
    for (;;) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) throw std::runtime_error("replay: no " + what + " within the timeout");
      if (auto f = transport_.receive(std::min(left, std::chrono::milliseconds(1000)))) {
        ++summary.messages_received;
        return std::move(*f);
      }
    }
  }

  void handle(Frame f) {
    const std::string& type = f.header.type;
    const std::string& device = f.header.device_name;
    if (type == "STATUS" && device == "JOB") {
      on_job_status(protocol::decode_status(f));
    } else if (is_result_device(type, device)) {
      results_.push_back(std::move(f));
    } else if (type == "STATUS") {
      const protocol::Status s = protocol::decode_status(f);
      if (s.code != 1) summary.problems.push_back("STATUS " + device + " " + s.error_name + ": " + s.message);
    } else if (type == "RTS_COMMAND" || (type == "STRING" && device.starts_with("ACK_"))) {
      const std::string text = type == "STRING" ? protocol::decode_string(f).text : protocol::decode_command(f).text;
      const protocol::XmlElement x = protocol::parse_xml_element(text);
      if (x.attribute("Status").value_or("") != "SUCCESS") {
        summary.problems.push_back("command " + x.attribute("Name").value_or("?") + " failed: " +
                                   x.attribute("Message").value_or(""));
      }
    }
  }

  void on_job_status(const protocol::Status& s) {
    const auto id = static_cast<std::uint64_t>(s.subcode);
    nlohmann::json j = nlohmann::json::parse(s.message, nullptr, false);
    if (s.error_name == "Queued") {
      ReplayJob job;
      job.ordinal = ++ordinals_;
      job.daemon_job_id = id;
      if (j.is_object()) {
        job.kind = j.value("kind", "");
        job.case_id = j.value("case", "");
      }
      pending_[id] = PendingJob{std::move(job), last_sent_};
      return;
    }
    if (s.error_name == "Running") return;
    auto it = pending_.find(id);
    if (it == pending_.end()) return;  // a job announced before the replay connected
    ReplayJob job = std::move(it->second.job);
    job.state = s.error_name;
    job.final_status_json = s.message;
    job.latency_s = std::chrono::duration<double>(Clock::now() - it->second.trigger_sent).count();
    if (job.kind == "register") {
      job.results = std::move(results_);
      for (const auto& r : job.results) {
        if (r.header.device_name != "PROVENANCE") continue;
        const auto p = nlohmann::json::parse(protocol::decode_string(r).text, nullptr, false);
        if (p.is_object() && p.contains("summary") && p["summary"].is_string()) job.provenance_summary = p["summary"];
      }
    }
    results_.clear();
    pending_.erase(it);
    if (job.state != "Done") summary.problems.push_back("job " + std::to_string(id) + " " + job.state + ": " + s.message);
    spdlog::info("replay: job {} ({} {}) {} after {:.3f} s", id, job.kind, job.case_id, job.state, job.latency_s);
    writer_.write_job(job);
    job.results.clear();
    summary.jobs.push_back(std::move(job));
  }

  struct PendingJob {
    ReplayJob job;
    Clock::time_point trigger_sent;
  };

  ReplayTransport& transport_;
  ResultWriter& writer_;
  const ReplayOptions& options_;
  std::map<std::uint64_t, PendingJob> pending_;
  std::vector<Frame> results_;
  Clock::time_point last_sent_ = Clock::now();
  int syncs_ = 0;
  int ordinals_ = 0;
};

bool is_select_case(const Frame& f) {
  try {
    const auto request = protocol::as_command_request(f);
    return request && request->name == "SelectCase";
  } catch (const protocol::ProtocolError&) {
    return false;
  }
}

}  // namespace

TcpReplayTransport::TcpReplayTransport(const std::string& host, std::uint16_t port,
                                       std::chrono::milliseconds connect_timeout)
    : stream_(protocol::TcpStream::connect(host == "localhost" ? "127.0.0.1" : host, port, connect_timeout)) {}

void TcpReplayTransport::send(std::span<const std::byte> message) {
  stream_.write_all({message}, std::chrono::milliseconds(30000));
}

std::optional<Frame> TcpReplayTransport::receive(std::chrono::milliseconds timeout) {
  try {
    auto f = protocol::receive_frame(stream_, reader_, protocol::ReadTimeouts{timeout, std::chrono::milliseconds(600000)});
    if (!f) throw protocol::ProtocolError("the daemon closed the connection");
    return f;
  } catch (const protocol::TimeoutError&) {
    return std::nullopt;
  }
}

std::pair<std::string, std::uint16_t> parse_host_port(const std::string& text) {
  const auto colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) throw std::invalid_argument("'" + text + "' is not HOST:PORT");
  const std::string p = text.substr(colon + 1);
  std::size_t used = 0;
  int port = -1;
  try {
    port = std::stoi(p, &used);
  } catch (const std::exception&) {
  }
  if (used != p.size() || port <= 0 || port > 65535) throw std::invalid_argument("'" + p + "' is not a TCP port (1..65535)");
  return {text.substr(0, colon), static_cast<std::uint16_t>(port)};
}

ReplaySummary replay_recording(const std::filesystem::path& recording, ReplayTransport& transport,
                               ResultWriter& writer, const ReplayOptions& options) {
  const auto start = Clock::now();
  protocol::RecordingReader reader(recording);
  Driver driver(transport, writer, options);
  std::optional<std::int64_t> previous_time;
  auto previous_sent = Clock::now();
  while (auto record = reader.next()) {
    if (record->direction != protocol::Direction::kReceived) continue;
    const Frame frame = protocol::frame_of(*record);
    // A recording of a replay holds the replay's own SYNC_ queries: they are not replayed.
    if (frame.header.type == "GET_STATUS" && frame.header.device_name.starts_with("SYNC_")) continue;
    if (options.real_speed && previous_time) {
      const auto gap = std::chrono::nanoseconds(record->arrival_time_ns - *previous_time);
      const auto due = previous_sent + gap;
      if (due > Clock::now()) std::this_thread::sleep_until(due);
    }
    previous_time = record->arrival_time_ns;
    previous_sent = Clock::now();
    driver.send(record->message);
    ++driver.summary.messages_sent;
    driver.sync();
    driver.wait_for_jobs();
    if (!options.overrides.empty() && is_select_case(frame)) {
      driver.send_overrides();
      driver.sync();
      driver.wait_for_jobs();
    }
  }
  if (reader.torn_tail()) {
    driver.summary.torn_tail = "recording cut at byte " + std::to_string(reader.torn_tail()->offset) + ": " +
                               reader.torn_tail()->reason;
  }
  driver.summary.wall_s = std::chrono::duration<double>(Clock::now() - start).count();
  return std::move(driver.summary);
}

}  // namespace brainshift::server
