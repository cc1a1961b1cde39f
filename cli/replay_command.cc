#include "cli/replay_command.h"

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "server/local_transport.h"
#include "server/replay.h"
#include "server/result_writer.h"
#include "server/service.h"

namespace brainshift::cli {

const char* const kReplayHelp = R"(brainshift replay - play a recorded session and write the results

Usage: brainshift replay FILE --to HOST:PORT [options]
       brainshift replay FILE --offline [options]

Sends the messages the daemon received in the recording FILE (written by serve --record),
in order and byte for byte, and after each one waits until every job it started has
finished; the results of each job go to <out>/job_<NNN>_<kind>_<case>/ (each message as
received, DEVICE.igtl, and job.json with its state and stage timings); summary.json lists
the jobs. --offline runs the same session in this process, without a daemon or sockets,
on a fresh case store, and writes the same files.

Options:
  --to HOST:PORT        the daemon to replay against
  --offline             no daemon: run the session in-process
  --out DIR             where results go (default replay-out)
  --speed real|fast     real keeps the recorded gaps between messages; fast (default)
                        sends as soon as the previous jobs are done
  --set KEY=VALUE       parameter override sent as SetParameters after each SelectCase of
                        the recording (repeatable), e.g. --set constraints.outlier_threshold_mm=2
  --config FILE         --offline: default parameters of the in-process daemon
  --store DIR           --offline: case store to use (default: a fresh <out>/offline-store)
  --job-timeout-s S     longest wait for one job (default 600)
)";

namespace {

void print_summary(const server::ReplaySummary& summary, const std::filesystem::path& out) {
  std::printf("replayed %zu message(s) in %.3f s; %zu job(s):\n", summary.messages_sent, summary.wall_s,
              summary.jobs.size());
  for (const auto& job : summary.jobs) {
    std::printf("  job %03d %-8s %-16s %-9s %8.3f s  %s\n", job.ordinal, job.kind.c_str(), job.case_id.c_str(),
                job.state.c_str(), job.latency_s,
                (out / server::RawMessageWriter::job_dir_name(job)).string().c_str());
    if (!job.provenance_summary.empty()) std::printf("      %s\n", job.provenance_summary.c_str());
  }
  for (const auto& p : summary.problems) std::printf("  problem: %s\n", p.c_str());
  if (summary.torn_tail) std::printf("  note: %s\n", summary.torn_tail->c_str());
  std::printf("results in %s\n", out.string().c_str());
}

void write_summary_json(const server::ReplaySummary& summary, const std::filesystem::path& out) {
  nlohmann::json jobs = nlohmann::json::array();
  for (const auto& job : summary.jobs) {
    jobs.push_back({{"ordinal", job.ordinal}, {"kind", job.kind}, {"case", job.case_id}, {"state", job.state},
                    {"latency_s", job.latency_s}, {"dir", server::RawMessageWriter::job_dir_name(job)}});
  }
  const nlohmann::json j{{"messages_sent", summary.messages_sent}, {"messages_received", summary.messages_received},
                         {"wall_s", summary.wall_s}, {"jobs", jobs}, {"problems", summary.problems}};
  std::ofstream(out / "summary.json") << j.dump(2) << "\n";
}

}  // namespace

int run_replay(const Arguments& args, const server::PipelineFactory& factory) {
  args.check_known({"to", "offline", "out", "speed", "set", "config", "store", "job-timeout-s"});
  if (args.positional().size() != 1) throw std::invalid_argument("replay needs exactly one recording FILE (see --help)");
  const std::filesystem::path recording = args.positional()[0];
  if (args.has("to") == args.has("offline")) throw std::invalid_argument("replay needs either --to HOST:PORT or --offline");
  server::ReplayOptions options;
  const std::string speed = args.get("speed", "fast");
  if (speed != "real" && speed != "fast") throw std::invalid_argument("--speed: '" + speed + "' is not real or fast");
  options.real_speed = speed == "real";
  options.overrides = args.all("set");
  for (const auto& o : options.overrides) {
    Parameters check;
    apply_parameter_override(check, o);  // refuse a bad key or value before anything is sent
  }
  const double job_timeout_s = args.get_double("job-timeout-s", 600);
  if (!(job_timeout_s > 0)) throw std::invalid_argument("--job-timeout-s must be > 0");
  options.job_timeout = std::chrono::milliseconds(static_cast<long long>(job_timeout_s * 1000));
  const std::filesystem::path out = args.get("out", "replay-out");
  server::RawMessageWriter writer(out);

  server::ReplaySummary summary;
  if (args.has("to")) {
    const auto [host, port] = server::parse_host_port(args.get("to", ""));
    server::TcpReplayTransport transport(host, port, std::chrono::milliseconds(10000));
    summary = server::replay_recording(recording, transport, writer, options);
  } else {
    Parameters defaults;
    if (args.has("config")) {
      defaults = load_parameters_yaml(args.get("config", ""));
    } else if (std::filesystem::exists(default_config_path())) {
      defaults = load_parameters_yaml(default_config_path());
    }
    server::ServiceOptions service_options;
    if (args.has("store")) {
      service_options.store_dir = args.get("store", "");
    } else {
      service_options.store_dir = out / "offline-store";
      std::filesystem::remove_all(service_options.store_dir);
    }
    const std::unique_ptr<server::Pipeline> pipeline = factory(defaults);
    server::Service service(service_options, *pipeline, defaults);
    server::LocalTransport transport(service);
    summary = server::replay_recording(recording, transport, writer, options);
  }
  write_summary_json(summary, out);
  print_summary(summary, out);
  for (const auto& job : summary.jobs) {
    if (job.state != "Done") return 3;
  }
  return 0;
}

}  // namespace brainshift::cli
