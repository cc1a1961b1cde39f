#include "server/daemon.h"

#include <arpa/inet.h>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include "protocol/frame_io.h"
#include "protocol/status_codec.h"

namespace brainshift::server {
namespace {

std::string errno_text() { return std::strerror(errno); }

std::uint32_t parse_ipv4(const std::string& text, const std::string& what) {
  in_addr a{};
  if (inet_pton(AF_INET, text.c_str(), &a) != 1) throw std::invalid_argument(what + " '" + text + "' is not an IPv4 address");
  return ntohl(a.s_addr);
}

std::string address_text(std::uint32_t host_order) {
  in_addr a{};
  a.s_addr = htonl(host_order);
  char buf[INET_ADDRSTRLEN] = {};
  inet_ntop(AF_INET, &a, buf, sizeof buf);
  return buf;
}

}  // namespace

AddressRule AddressRule::parse(const std::string& text) {
  const auto slash = text.find('/');
  AddressRule r;
  int bits = 32;
  if (slash != std::string::npos) {
    const std::string b = text.substr(slash + 1);
    std::size_t used = 0;
    try {
      bits = std::stoi(b, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != b.size() || bits < 0 || bits > 32) {
      throw std::invalid_argument("allow-list entry '" + text + "': prefix length '" + b + "' is not in 0..32");
    }
  }
  r.mask = bits == 0 ? 0u : ~0u << (32 - bits);
  r.network = parse_ipv4(text.substr(0, slash), "allow-list entry") & r.mask;
  return r;
}

Daemon::Daemon(DaemonOptions options, Pipeline& pipeline, Parameters defaults) : options_(std::move(options)) {
  for (const auto& a : options_.allow) allow_.push_back(AddressRule::parse(a));
  const std::uint32_t bind_ip = parse_ipv4(options_.bind_address, "bind address");
  if (::pipe2(wake_pipe_, O_CLOEXEC | O_NONBLOCK) != 0) throw std::runtime_error("pipe2 failed: " + errno_text());
  listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (listen_fd_ < 0) throw std::runtime_error("socket() failed: " + errno_text());
  const int one = 1;
  ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(options_.port);
  addr.sin_addr.s_addr = htonl(bind_ip);
  const std::string where = options_.bind_address + ":" + std::to_string(options_.port);
  if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 || ::listen(listen_fd_, 64) != 0) {
    const std::string why = errno_text();
    ::close(listen_fd_);
    throw std::runtime_error("cannot listen on " + where + ": " + why);
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  port_ = ntohs(bound.sin_port);
  service_ = std::make_unique<Service>(options_.service, pipeline, std::move(defaults));
  spdlog::info("listening on {}:{}{}", options_.bind_address, port_,
               allow_.empty() ? "" : " (" + std::to_string(allow_.size()) + " allow-list entries)");
}

Daemon::~Daemon() {
  for (auto& c : connections_) c->request_stop();
  connections_.clear();
  service_.reset();
  if (listen_fd_ >= 0) ::close(listen_fd_);
  for (int fd : wake_pipe_) {
    if (fd >= 0) ::close(fd);
  }
}

void Daemon::request_stop() {
  const char byte = 1;
  [[maybe_unused]] const auto n = ::write(wake_pipe_[1], &byte, 1);
}

void Daemon::reap() {
  std::erase_if(connections_, [](const std::shared_ptr<Connection>& c) {
    if (!c->finished()) return false;
    c->join();
    return true;
  });
}

void Daemon::accept_one() {
  sockaddr_in peer{};
  socklen_t len = sizeof peer;
  const int fd = ::accept4(listen_fd_, reinterpret_cast<sockaddr*>(&peer), &len, SOCK_CLOEXEC | SOCK_NONBLOCK);
  if (fd < 0) {
    if (errno != EAGAIN && errno != EINTR && errno != ECONNABORTED) spdlog::warn("accept failed: {}", errno_text());
    return;
  }
  const std::uint32_t ip = ntohl(peer.sin_addr.s_addr);
  const std::string who = address_text(ip) + ":" + std::to_string(ntohs(peer.sin_port));
  protocol::TcpStream stream(fd);
  if (!allow_.empty() && std::none_of(allow_.begin(), allow_.end(), [&](const AddressRule& r) { return r.matches(ip); })) {
    spdlog::warn("refused {}: not on the allow-list", who);
    return;  // closed by stream's destructor
  }
  reap();
  if (connections_.size() >= options_.max_connections) {
    spdlog::warn("refused {}: {} connections already open", who, connections_.size());
    try {
      const protocol::Envelope env{protocol::HeaderVersion::kV1, "BRAINSHIFT", 0, 0, {}};
      protocol::send_message(stream, protocol::encode_status(protocol::status_for(protocol::ErrorKind::kOutOfResources,
                                                                                  "too many connections"), env),
                             std::chrono::milliseconds(200));
    } catch (const protocol::ProtocolError&) {
    }
    return;
  }
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  auto connection = std::make_shared<Connection>(*service_, send_gate_, std::move(stream), fd, who, options_.connection);
  connection->start();
  connections_.push_back(std::move(connection));
}

void Daemon::run() {
  for (;;) {
    pollfd fds[2] = {{listen_fd_, POLLIN, 0}, {wake_pipe_[0], POLLIN, 0}};
    const int r = ::poll(fds, 2, 200);
    if (r < 0 && errno != EINTR) throw std::runtime_error("poll failed: " + errno_text());
    if (r > 0 && (fds[1].revents & POLLIN)) break;
    if (r > 0 && (fds[0].revents & POLLIN)) accept_one();
    reap();
  }
  spdlog::info("shutting down: {} connection(s), cancelling jobs", connections_.size());
  ::close(listen_fd_);
  listen_fd_ = -1;
  service_->shutdown();
  for (auto& c : connections_) c->request_stop();
  for (auto& c : connections_) c->join();
  connections_.clear();
  spdlog::info("shut down cleanly");
}

}  // namespace brainshift::server
