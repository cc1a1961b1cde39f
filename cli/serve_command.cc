#include "cli/serve_command.h"

#include <csignal>
#include <spdlog/spdlog.h>
#include <sstream>

#include "server/atomic_file.h"

namespace brainshift::cli {

const char* const kServeHelp = R"(brainshift serve - the brain-shift correction daemon (OpenIGTLink)

Accepts navigation consoles, planning stations and replays over OpenIGTLink (header v1
and v2). Device names, commands and policies: server/README.md. SIGTERM or SIGINT shuts
down cleanly: running jobs are cancelled (STATUS code 19), queued messages are sent,
files are closed.

Options:
  --port N                 TCP port (default 18944; 0 picks a free one, see --port-file)
  --bind ADDR              IPv4 address to listen on (default 127.0.0.1; 0.0.0.0 for all)
  --allow LIST             admit only these peers: comma-separated a.b.c.d or a.b.c.d/bits
                           (repeatable; default: everyone who can reach the address)
  --store DIR              case store (default ./brainshift-store); survives restarts
  --record FILE            record every received message to FILE (.igtlrec, appended)
  --config FILE            default parameters of new cases (default config/brainshift.yaml)
  --set KEY=VALUE          override one default parameter (repeatable)
  --max-connections N      peers served at once (default 32)
  --build-timeout-s S      longest model build (default 3600)
  --register-timeout-s S   longest registration (default 120)
  --stall-timeout-s S      longest silence inside a message before the peer is dropped (default 10)
  --port-file FILE         write the port actually bound to FILE (for --port 0)
  --log-level LEVEL        trace, debug, info (default), warn, error
)";

namespace {

server::Daemon* g_daemon = nullptr;

extern "C" void on_stop_signal(int) {
  if (g_daemon) g_daemon->request_stop();  // one write to a pipe: async-signal-safe
}

std::chrono::milliseconds seconds_flag(const Arguments& args, const std::string& flag, double fallback_s) {
  const double s = args.get_double(flag, fallback_s);
  if (!(s > 0)) throw std::invalid_argument("--" + flag + ": " + std::to_string(s) + " is not a positive time in s");
  return std::chrono::milliseconds(static_cast<long long>(s * 1000));
}

std::vector<std::string> split_commas(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

}  // namespace

server::DaemonOptions serve_options(const Arguments& args) {
  server::DaemonOptions o;
  const int port = args.get_int("port", 18944);
  if (port < 0 || port > 65535) throw std::invalid_argument("--port: " + std::to_string(port) + " is not in 0..65535");
  o.port = static_cast<std::uint16_t>(port);
  o.bind_address = args.get("bind", "127.0.0.1");
  for (const auto& list : args.all("allow")) {
    for (const auto& entry : split_commas(list)) {
      server::AddressRule::parse(entry);  // throws naming a malformed entry
      o.allow.push_back(entry);
    }
  }
  const int max_connections = args.get_int("max-connections", 32);
  if (max_connections < 1) throw std::invalid_argument("--max-connections: " + std::to_string(max_connections) + " < 1");
  o.max_connections = static_cast<std::size_t>(max_connections);
  o.service.store_dir = args.get("store", "brainshift-store");
  if (args.has("record")) o.service.record_path = args.get("record", "");
  o.service.build_timeout = seconds_flag(args, "build-timeout-s", 3600);
  o.service.register_timeout = seconds_flag(args, "register-timeout-s", 120);
  o.connection.stall_timeout = seconds_flag(args, "stall-timeout-s", 10);
  return o;
}

int run_serve(const Arguments& args, const server::PipelineFactory& factory) {
  args.check_known({"port", "bind", "allow", "store", "record", "config", "set", "max-connections", "build-timeout-s",
                    "register-timeout-s", "stall-timeout-s", "port-file", "log-level"});
  spdlog::set_level(spdlog::level::from_str(args.get("log-level", "info")));
  const server::DaemonOptions options = serve_options(args);
  const Parameters defaults = load_parameters(args);
  defaults.validate();
  const std::unique_ptr<server::Pipeline> pipeline = factory(defaults);
  spdlog::info("pipeline: {}", pipeline->name());
  server::Daemon daemon(options, *pipeline, defaults);
  if (args.has("port-file")) {
    const std::string text = std::to_string(daemon.port()) + "\n";  // atomic: a reader never sees half
    server::write_file_atomically(args.get("port-file", ""), {std::as_bytes(std::span<const char>(text.data(), text.size()))});
  }
  g_daemon = &daemon;
  struct sigaction action {};
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGTERM, &action, nullptr);
  sigaction(SIGINT, &action, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  daemon.run();
  g_daemon = nullptr;
  return 0;
}

}  // namespace brainshift::cli
