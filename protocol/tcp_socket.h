// Thin POSIX TCP helper with timeouts (poll), for OpenIGTLink peers.
//
// TcpListener binds an address (127.0.0.1 by default; port 0 picks a free port, read it back
// with port()) and accepts with a timeout. TcpStream reads and writes with a timeout per call
// and a gather write for WireMessage pieces; SIGPIPE is suppressed (MSG_NOSIGNAL). Every
// failure throws ProtocolError naming the address, port or errno text; a timeout throws
// TimeoutError so callers can tell a stalled peer from a broken one. Sockets close on
// destruction. No threads, no global state.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "protocol/error.h"

namespace brainshift::protocol {

class TimeoutError : public ProtocolError {
 public:
  using ProtocolError::ProtocolError;
};

using Milliseconds = std::chrono::milliseconds;

class TcpStream {
 public:
  TcpStream() = default;
  explicit TcpStream(int fd) : fd_(fd) {}
  TcpStream(TcpStream&& o) noexcept : fd_(o.fd_) { o.fd_ = -1; }
  TcpStream& operator=(TcpStream&& o) noexcept;
  TcpStream(const TcpStream&) = delete;
  TcpStream& operator=(const TcpStream&) = delete;
  ~TcpStream();

  static TcpStream connect(const std::string& ipv4, std::uint16_t port, Milliseconds timeout);

  // Reads at most buffer.size() bytes; returns 0 when the peer closed the connection.
  std::size_t read_some(std::span<std::byte> buffer, Milliseconds timeout);
  // Writes every byte of every piece, in order, each poll waiting at most `timeout`. When a
  // poll times out, `keep_waiting` (if given) decides: true polls again, false (or none)
  // throws TimeoutError. A writer that must not give up on a slow reader, yet must stop on
  // request, passes a short timeout and a predicate.
  void write_all(std::vector<std::span<const std::byte>> pieces, Milliseconds timeout,
                 const std::function<bool()>& keep_waiting = nullptr);
  // Waits until a write would take bytes (or the connection failed, which the next write
  // reports); false after `timeout`.
  bool wait_writable(Milliseconds timeout);
  void shutdown_write();
  bool is_open() const { return fd_ >= 0; }
  void close();

 private:
  int fd_ = -1;
};

class TcpListener {
 public:
  explicit TcpListener(const std::string& ipv4 = "127.0.0.1", std::uint16_t port = 0);
  TcpListener(const TcpListener&) = delete;
  TcpListener& operator=(const TcpListener&) = delete;
  ~TcpListener();

  std::uint16_t port() const { return port_; }
  TcpStream accept(Milliseconds timeout);

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
};

}  // namespace brainshift::protocol
