#include "protocol/tcp_socket.h"

#include <arpa/inet.h>
#include <cerrno>
#include <climits>
#include <cstring>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

namespace brainshift::protocol {
namespace {

std::string errno_text(int err) { return std::string(std::strerror(err)); }

sockaddr_in make_address(const std::string& ipv4, std::uint16_t port) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  if (inet_pton(AF_INET, ipv4.c_str(), &addr.sin_addr) != 1) {
    throw ProtocolError("'" + ipv4 + "' is not an IPv4 address");
  }
  return addr;
}

// Waits until fd is ready for `events`; throws TimeoutError after `timeout`.
void wait_for(int fd, short events, Milliseconds timeout, const char* what) {
  pollfd p{fd, events, 0};
  for (;;) {
    const int r = ::poll(&p, 1, static_cast<int>(timeout.count()));
    if (r > 0) return;
    if (r == 0) {
      throw TimeoutError(std::string(what) + " timed out after " +
                         std::to_string(timeout.count()) + " ms");
    }
    if (errno != EINTR) throw ProtocolError(std::string(what) + ": poll failed: " + errno_text(errno));
  }
}

}  // namespace

TcpStream& TcpStream::operator=(TcpStream&& o) noexcept {
  if (this != &o) {
    close();
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}

TcpStream::~TcpStream() { close(); }

void TcpStream::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

TcpStream TcpStream::connect(const std::string& ipv4, std::uint16_t port, Milliseconds timeout) {
  const sockaddr_in addr = make_address(ipv4, port);
  TcpStream s(::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0));
  if (s.fd_ < 0) throw ProtocolError("socket() failed: " + errno_text(errno));
  const std::string where = ipv4 + ":" + std::to_string(port);
  if (::connect(s.fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    if (errno != EINPROGRESS) throw ProtocolError("connect to " + where + " failed: " + errno_text(errno));
    wait_for(s.fd_, POLLOUT, timeout, ("connect to " + where).c_str());
    int err = 0;
    socklen_t len = sizeof err;
    ::getsockopt(s.fd_, SOL_SOCKET, SO_ERROR, &err, &len);
    if (err != 0) throw ProtocolError("connect to " + where + " failed: " + errno_text(err));
  }
  const int one = 1;
  ::setsockopt(s.fd_, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return s;
}

std::size_t TcpStream::read_some(std::span<std::byte> buffer, Milliseconds timeout) {
  if (fd_ < 0) throw ProtocolError("read on a closed socket");
  for (;;) {
    wait_for(fd_, POLLIN, timeout, "read");
    const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), 0);
    if (n >= 0) return static_cast<std::size_t>(n);
    if (errno != EINTR && errno != EAGAIN && errno != EWOULDBLOCK) {
      throw ProtocolError("recv failed: " + errno_text(errno));
    }
  }
}

void TcpStream::write_all(std::vector<std::span<const std::byte>> pieces, Milliseconds timeout,
                          const std::function<bool()>& keep_waiting) {
  if (fd_ < 0) throw ProtocolError("write on a closed socket");
  std::vector<iovec> iov;
  for (auto p : pieces) {
    if (!p.empty()) iov.push_back(iovec{const_cast<std::byte*>(p.data()), p.size()});
  }
  std::size_t first = 0;
  while (first < iov.size()) {
    msghdr msg{};
    msg.msg_iov = iov.data() + first;
    msg.msg_iovlen = std::min<std::size_t>(iov.size() - first, IOV_MAX);
    const ssize_t n = ::sendmsg(fd_, &msg, MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno == EAGAIN || errno == EWOULDBLOCK) {
        try {
          wait_for(fd_, POLLOUT, timeout, "write");
        } catch (const TimeoutError&) {
          if (!keep_waiting || !keep_waiting()) throw;
        }
        continue;
      }
      throw ProtocolError("send failed: " + errno_text(errno));
    }
    auto left = static_cast<std::size_t>(n);
    while (first < iov.size() && left >= iov[first].iov_len) {
      left -= iov[first].iov_len;
      ++first;
    }
    if (left > 0) {
      iov[first].iov_base = static_cast<char*>(iov[first].iov_base) + left;
      iov[first].iov_len -= left;
    }
  }
}

bool TcpStream::wait_writable(Milliseconds timeout) {
  if (fd_ < 0) throw ProtocolError("wait on a closed socket");
  try {
    wait_for(fd_, POLLOUT, timeout, "write");
    return true;
  } catch (const TimeoutError&) {
    return false;
  }
}

void TcpStream::shutdown_write() {
  if (fd_ >= 0) ::shutdown(fd_, SHUT_WR);
}

TcpListener::TcpListener(const std::string& ipv4, std::uint16_t port) {
  const sockaddr_in addr = make_address(ipv4, port);
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd_ < 0) throw ProtocolError("socket() failed: " + errno_text(errno));
  const int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  const std::string where = ipv4 + ":" + std::to_string(port);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 || ::listen(fd_, 8) != 0) {
    const int err = errno;
    ::close(fd_);
    throw ProtocolError("cannot listen on " + where + ": " + errno_text(err));
  }
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  port_ = ntohs(bound.sin_port);
}

TcpListener::~TcpListener() {
  if (fd_ >= 0) ::close(fd_);
}

TcpStream TcpListener::accept(Milliseconds timeout) {
  for (;;) {
    wait_for(fd_, POLLIN, timeout, ("accept on port " + std::to_string(port_)).c_str());
    const int fd = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC | SOCK_NONBLOCK);
    if (fd >= 0) {
      const int one = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
      return TcpStream(fd);
    }
    if (errno != EINTR && errno != EAGAIN && errno != ECONNABORTED) {
      throw ProtocolError("accept on port " + std::to_string(port_) + " failed: " + errno_text(errno));
    }
  }
}

}  // namespace brainshift::protocol
