#include "server/daemon_bench.h"

#include <algorithm>
#include <atomic>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "protocol/command_codec.h"
#include "protocol/frame_io.h"
#include "protocol/query_codec.h"
#include "protocol/status_codec.h"
#include "protocol/status_query.h"
#include "protocol/transform_codec.h"
#include "server/daemon.h"
#include "server/device_names.h"
#include "server/replay.h"
#include "server/result_writer.h"

namespace brainshift::server {
namespace {

using Clock = std::chrono::steady_clock;
using json = nlohmann::json;

double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct TrackerSample {
  bool job_running = false;
  int transforms = 0;
  double burst_s = 0;  // from the first TRANSFORM sent to the GET_STATUS answer
  double query_rtt_s = 0;
};

json summarize(const std::vector<TrackerSample>& samples) {
  if (samples.empty()) return json{{"bursts", 0}};
  std::vector<double> rtt, burst;
  double transforms = 0;
  double seconds = 0;
  for (const auto& s : samples) {
    rtt.push_back(s.query_rtt_s);
    burst.push_back(s.burst_s);
    transforms += s.transforms;
    seconds += s.burst_s;
  }
  std::sort(rtt.begin(), rtt.end());
  std::sort(burst.begin(), burst.end());
  return json{{"bursts", samples.size()},
              {"transforms_per_s_while_sending", transforms / seconds},
              {"burst_to_answer_median_ms", 1e3 * burst[burst.size() / 2]},
              {"burst_to_answer_p99_ms", 1e3 * burst[burst.size() * 99 / 100]},
              {"query_rtt_median_ms", 1e3 * rtt[rtt.size() / 2]},
              {"query_rtt_max_ms", 1e3 * rtt.back()}};
}

// Streams TRANSFORM bursts until `stop`; each burst ends with a GET_STATUS whose answer
// tells that every TRANSFORM before it was handled and whether a registration is running.
std::vector<TrackerSample> run_tracker(const std::string& host, std::uint16_t port, int burst, double rate,
                                       const std::atomic<bool>& stop) {
  std::vector<TrackerSample> samples;
  protocol::TcpStream stream = protocol::TcpStream::connect(host, port, std::chrono::milliseconds(5000));
  protocol::FrameReader reader;
  protocol::Pose pose;
  const auto timeout = std::chrono::milliseconds(60000);
  // A tracker is on no case: it gets no job STATUS and no results (server/README.md).
  protocol::CommandMessage select{1, "SelectCase", 3, "<Command Name=\"SelectCase\" Case=\"bench_tracker\"/>"};
  protocol::send_message(stream, protocol::encode_command("COMMAND", select, {protocol::HeaderVersion::kV1, "Tracker", 0, 0, {}}),
                         timeout);
  for (int n = 0; !stop.load(); ++n) {
    TrackerSample s;
    const auto start = Clock::now();
    for (int i = 0; i < burst; ++i) {
      pose.X_ras_device[3] = i;
      protocol::send_message(stream, protocol::encode_transform(pose, {protocol::HeaderVersion::kV1, "Tracker", 0, 0, {}}),
                             timeout);
    }
    const auto query = Clock::now();
    const std::string device = "BENCH" + std::to_string(n % 1000);
    protocol::send_message(stream, protocol::encode_query("GET_STATUS", {protocol::HeaderVersion::kV1, device, 0, 0, {}}),
                           timeout);
    for (;;) {
      auto f = protocol::receive_frame(stream, reader, protocol::ReadTimeouts{timeout, timeout});
      if (!f) return samples;
      if (f->header.type != "STATUS" || f->header.device_name != device) continue;
      s.query_rtt_s = seconds_since(query);
      s.burst_s = seconds_since(start);
      const json j = json::parse(protocol::decode_status(*f).message, nullptr, false);
      if (j.is_object()) {
        for (const auto& job : j["jobs"]) s.job_running = s.job_running || (job["kind"] == "register" && job["state"] == "Running");
      }
      break;
    }
    s.transforms = burst;
    samples.push_back(s);
    if (rate > 0) std::this_thread::sleep_until(start + std::chrono::duration<double>(burst / rate));
  }
  return samples;
}

struct ViewerSample {
  std::uint64_t bytes = 0;
  std::vector<double> query_rtt_s;            // the querying viewer's GET_STATUS round trips
  std::vector<double> streaming_query_rtt_s;  // those of them made while results streamed
};

json rtt_figures(std::vector<double> rtt) {
  std::sort(rtt.begin(), rtt.end());
  return json{{"queries", rtt.size()},
              {"query_rtt_median_ms", rtt.empty() ? 0 : 1e3 * rtt[rtt.size() / 2]},
              {"query_rtt_p99_ms", rtt.empty() ? 0 : 1e3 * rtt[rtt.size() * 99 / 100]},
              {"query_rtt_max_ms", rtt.empty() ? 0 : 1e3 * rtt.back()}};
}

// A viewer: selects the case and reads until `stop`; if `query`, sends a GET_STATUS every
// `query_interval` and times each answer. `inside_sets` counts the viewers between the
// DISPLACEMENT and the PROVENANCE of a result set: a query counts as made while results
// stream when one was at the time it was sent, or a result message arrived before its answer.
ViewerSample run_viewer(const std::string& host, std::uint16_t port, const std::string& case_id, bool query,
                        std::chrono::milliseconds query_interval, std::atomic<int>& inside_sets,
                        const std::atomic<bool>& stop) {
  ViewerSample sample;
  protocol::TcpStream stream = protocol::TcpStream::connect(host, port, std::chrono::milliseconds(5000));
  protocol::FrameReader reader;
  const auto timeout = std::chrono::milliseconds(60000);
  protocol::CommandMessage select{1, "SelectCase", 3, "<Command Name=\"SelectCase\" Case=\"" + case_id + "\"/>"};
  protocol::send_message(stream, protocol::encode_command("COMMAND", select, {protocol::HeaderVersion::kV1, "Viewer", 0, 0, {}}),
                         timeout);
  bool asked = false;  // a query is out, sent at asked_at
  Clock::time_point asked_at{};
  bool inside_set = false;
  bool asked_while_streaming = false;
  std::string device;
  auto last_query = Clock::now();
  for (int n = 0; !stop.load();) {
    if (query && !asked && Clock::now() - last_query >= query_interval) {
      device = "VIEWQ" + std::to_string(n++ % 1000);
      last_query = Clock::now();
      asked = true;
      asked_at = last_query;
      asked_while_streaming = inside_sets.load() > 0;
      protocol::send_message(stream, protocol::encode_query("GET_STATUS", {protocol::HeaderVersion::kV1, device, 0, 0, {}}),
                             timeout);
    }
    try {
      auto f = protocol::receive_frame(stream, reader,
                                       protocol::ReadTimeouts{query ? query_interval : std::chrono::milliseconds(20), timeout});
      if (!f) break;
      sample.bytes += f->raw_header.size() + f->body.size();
      if (is_registration_result(f->header.device_name)) {  // DISPLACEMENT .. PROVENANCE
        const bool inside = f->header.device_name != kProvenance;
        if (inside != inside_set) inside_sets += inside ? 1 : -1;
        inside_set = inside;
        asked_while_streaming = asked_while_streaming || asked;
      }
      if (asked && f->header.type == "STATUS" && f->header.device_name == device) {
        sample.query_rtt_s.push_back(seconds_since(asked_at));
        if (asked_while_streaming) sample.streaming_query_rtt_s.push_back(sample.query_rtt_s.back());
        asked = false;
      }
    } catch (const protocol::TimeoutError&) {
      // silence between messages: poll the stop flag and the query clock
    }
  }
  return sample;
}

// Keeps the job records, writes nothing (the benchmark measures the wire, not the disk).
class DiscardingWriter : public ResultWriter {
 public:
  void write_job(const ReplayJob&) override {}
};

}  // namespace

namespace {

// The daemon's own status JSON, from a GET_STATUS on a fresh connection.
json daemon_status(const std::string& host, std::uint16_t port) {
  return json::parse(protocol::query_status(host, port, std::chrono::milliseconds(10000), "BENCH_END").message, nullptr,
                     false);
}

// The tracker, the viewers and the replay against the daemon at host:port; the report
// without its memory figures.
json run_peers(const DaemonBenchOptions& options, const std::string& host, std::uint16_t port) {
  std::atomic<bool> stop{false};
  std::vector<TrackerSample> samples;
  std::thread tracker([&] { samples = run_tracker(host, port, options.transform_burst, options.transforms_per_second, stop); });
  std::vector<ViewerSample> viewer_samples(static_cast<std::size_t>(options.viewers));
  std::vector<std::thread> viewers;
  std::atomic<int> inside_sets{0};
  for (int v = 0; v < options.viewers; ++v) {
    viewers.emplace_back([&, v] {
      viewer_samples[v] = run_viewer(host, port, options.case_id, v == 0, options.query_interval, inside_sets, stop);
    });
  }
  ReplaySummary summary;
  std::string error;
  try {
    TcpReplayTransport transport(host, port, std::chrono::milliseconds(5000));
    DiscardingWriter writer;
    summary = replay_recording(options.recording, transport, writer, ReplayOptions{});
  } catch (const std::exception& e) {
    error = e.what();
  }
  stop.store(true);
  tracker.join();
  for (auto& v : viewers) v.join();

  std::vector<TrackerSample> during, idle;
  for (const auto& s : samples) (s.job_running ? during : idle).push_back(s);
  json jobs = json::array();
  for (const auto& j : summary.jobs) {
    jobs.push_back({{"ordinal", j.ordinal}, {"kind", j.kind}, {"case", j.case_id}, {"state", j.state},
                    {"latency_s", j.latency_s}, {"daemon_status", json::parse(j.final_status_json, nullptr, false)}});
  }
  json report{{"recording", options.recording.string()},
              {"messages_sent", summary.messages_sent},
              {"wall_s", summary.wall_s},
              {"jobs", jobs},
              {"transform_while_registering", summarize(during)},
              {"transform_otherwise", summarize(idle)},
              {"problems", summary.problems}};
  if (options.viewers > 0) {
    json bytes = json::array();
    for (const auto& v : viewer_samples) bytes.push_back(v.bytes);
    json viewers = rtt_figures(viewer_samples.front().query_rtt_s);
    viewers["count"] = options.viewers;
    viewers["bytes_received"] = bytes;
    viewers["while_streaming"] = rtt_figures(viewer_samples.front().streaming_query_rtt_s);
    report["viewers"] = viewers;
  }
  if (!error.empty()) report["error"] = error;
  return report;
}

}  // namespace

std::string run_daemon_bench(const DaemonBenchOptions& options, Pipeline& pipeline, const Parameters& defaults) {
  std::filesystem::remove_all(options.work_dir);
  std::filesystem::create_directories(options.work_dir);
  DaemonOptions daemon_options;
  daemon_options.port = 0;
  daemon_options.service.store_dir = options.work_dir / "store";
  Daemon daemon(daemon_options, pipeline, defaults);
  std::thread serving([&] { daemon.run(); });
  const MemoryUse before = memory_use();
  json report = run_peers(options, "127.0.0.1", daemon.port());
  const MemoryUse after = memory_use();
  daemon.request_stop();
  serving.join();
  report["pipeline"] = pipeline.name();
  report["rss_kib_before"] = before.rss_kib;
  report["rss_kib_after"] = after.rss_kib;
  report["peak_rss_kib"] = after.peak_rss_kib;  // daemon and peers: one process
  return report.dump(2);
}

std::string run_daemon_bench_against(const DaemonBenchOptions& options, const std::string& host, std::uint16_t port) {
  const json before = daemon_status(host, port);
  json report = run_peers(options, host, port);
  const json after = daemon_status(host, port);
  report["pipeline"] = after.value("pipeline", "");
  report["daemon"] = host + ":" + std::to_string(port);
  report["rss_kib_before"] = before.value("rss_kib", 0);
  report["rss_kib_after"] = after.value("rss_kib", 0);
  report["peak_rss_kib"] = after.value("peak_rss_kib", 0);  // the daemon's own, since it started
  return report.dump(2);
}

}  // namespace brainshift::server
