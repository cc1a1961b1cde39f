// Daemon: the network side of `brainshift serve`: a listening socket, an optional client
// allow-list, one Connection per peer, and a clean shutdown.
//
// Binds `bind_address:port` (default 127.0.0.1:18944; port 0 picks a free port, see port()).
// A peer whose IPv4 address matches no allow-list entry ("a.b.c.d" or "a.b.c.d/bits"; an
// empty list admits everyone) is closed at once and logged; beyond `max_connections`
// peers a newcomer gets a STATUS OutOfResources and is closed. run() accepts until
// request_stop() (async-signal-safe: one write to a pipe), then stops accepting, cancels
// every job (Service::shutdown: lanes joined, recording closed), lets each connection send
// what it has queued, and joins every thread before returning.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "server/connection.h"
#include "server/service.h"

namespace brainshift::server {

struct DaemonOptions {
  std::string bind_address = "127.0.0.1";
  std::uint16_t port = 18944;
  std::vector<std::string> allow;  // IPv4 addresses or CIDR blocks; empty admits all
  std::size_t max_connections = 32;
  ConnectionOptions connection;
  ServiceOptions service;
};

// One allow-list entry; throws std::invalid_argument naming a malformed entry.
struct AddressRule {
  std::uint32_t network = 0;  // host byte order
  std::uint32_t mask = 0;
  static AddressRule parse(const std::string& text);
  bool matches(std::uint32_t address) const { return (address & mask) == network; }
};

class Daemon {
 public:
  // Binds and listens (throws std::runtime_error naming the address), opens the store.
  Daemon(DaemonOptions options, Pipeline& pipeline, Parameters defaults);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  std::uint16_t port() const { return port_; }
  void run();
  void request_stop();
  Service& service() { return *service_; }

 private:
  void accept_one();
  void reap();

  DaemonOptions options_;
  std::vector<AddressRule> allow_;
  int listen_fd_ = -1;
  int wake_pipe_[2] = {-1, -1};
  std::uint16_t port_ = 0;
  std::unique_ptr<Service> service_;
  SendGate send_gate_;  // before connections_: their writers give it back as they end
  std::vector<std::shared_ptr<Connection>> connections_;
};

}  // namespace brainshift::server
