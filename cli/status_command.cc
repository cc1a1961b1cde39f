#include "cli/status_command.h"

#include <cstdio>
#include <stdexcept>

#include "protocol/status_query.h"
#include "server/replay.h"

namespace brainshift::cli {

const char* const kStatusHelp = R"(brainshift status - ask a running daemon how it is

Usage: brainshift status --to HOST:PORT [--timeout-ms N]

Connects to the daemon, sends one GET_STATUS and prints the message of its STATUS answer
on stdout: a JSON object with pipeline, uptime_s, sessions, active_case, cases, jobs,
transforms_received, rss_kib and peak_rss_kib (server/README.md). Exit code 0 when the
daemon answered OK; 1, with an error naming HOST:PORT, when the connection is refused,
no answer comes within the timeout, or the daemon answers with an error STATUS.

Options:
  --to HOST:PORT     the daemon (IPv4 address or localhost), e.g. 127.0.0.1:18944
  --timeout-ms N     longest wait for the connection and the answer together (default 5000)
)";

int run_status(const Arguments& args) {
  args.check_known({"to", "timeout-ms"});
  if (!args.positional().empty()) throw std::invalid_argument("status takes no FILE (see --help)");
  if (!args.has("to")) throw std::invalid_argument("status needs --to HOST:PORT");
  const std::string to = args.get("to", "");
  const auto [host, port] = server::parse_host_port(to);
  const int timeout_ms = args.get_int("timeout-ms", 5000);
  if (timeout_ms <= 0) throw std::invalid_argument("--timeout-ms: " + std::to_string(timeout_ms) + " is not > 0");
  protocol::Status status;
  try {
    status = protocol::query_status(host == "localhost" ? "127.0.0.1" : host, port, protocol::Milliseconds(timeout_ms));
  } catch (const protocol::ProtocolError& e) {
    throw std::runtime_error("no status from the daemon at " + to + ": " + e.what());
  }
  if (status.code != protocol::status_for(protocol::ErrorKind::kOk, "").code) {
    throw std::runtime_error("the daemon at " + to + " answered STATUS code " + std::to_string(status.code) + " " +
                             status.error_name + ": " + status.message);
  }
  std::printf("%s\n", status.message.c_str());
  return 0;
}

}  // namespace brainshift::cli
