#include "server/connection.h"

#include <spdlog/spdlog.h>
#include <sys/socket.h>

#include "protocol/frame_io.h"

namespace brainshift::server {
namespace {
using Clock = std::chrono::steady_clock;
}

protocol::ErrorKind framing_error_kind(const std::string& what) {
  if (what.find("CRC64") != std::string::npos) return protocol::ErrorKind::kChecksum;
  if (what.find("more than the limit") != std::string::npos) return protocol::ErrorKind::kTooLarge;
  return protocol::ErrorKind::kInvalidInput;
}

Connection::Connection(Service& service, protocol::TcpStream stream, int fd, std::string peer,
                       ConnectionOptions options)
    : service_(service), stream_(std::move(stream)), fd_(fd), peer_(std::move(peer)), options_(options) {}

Connection::~Connection() {
  request_stop();
  join();
}

void Connection::start() {
  session_ = service_.open_session(shared_from_this(), peer_);
  reader_ = std::thread([this] { read_loop(); });
  writer_ = std::thread([this] { write_loop(); });
}

void Connection::request_stop() { stop_.store(true); }

void Connection::join() {
  if (reader_.joinable()) reader_.join();
  if (writer_.joinable()) writer_.join();
}

void Connection::post(OutgoingMessage message) {
  {
    std::lock_guard lock(mutex_);
    if (dropped_) return;
    queued_bytes_ += message.wire.size();
    if (queued_bytes_ > options_.max_queued_bytes) {
      queue_.clear();
      dropped_ = true;
      spdlog::warn("session {} ({}): more than {} bytes wait for the peer; dropping the connection", session_, peer_,
                   options_.max_queued_bytes);
      ::shutdown(fd_, SHUT_RDWR);
    } else {
      queue_.push_back(std::move(message));
    }
  }
  wake_.notify_one();
}

void Connection::drop(const std::string& why) {
  {
    std::lock_guard lock(mutex_);
    if (!dropped_) spdlog::warn("session {} ({}): {}; connection dropped", session_, peer_, why);
    dropped_ = true;
    queue_.clear();
  }
  stop_.store(true);
  ::shutdown(fd_, SHUT_RDWR);
  wake_.notify_one();
}

void Connection::read_loop() {
  protocol::FrameReader reader(options_.limits);
  Clock::time_point message_start = Clock::now();
  Clock::time_point last_byte = message_start;
  while (!stop_.load()) {
    std::size_t n = 0;
    try {
      n = stream_.read_some(reader.writable(), options_.poll_interval);
    } catch (const protocol::TimeoutError&) {
      if (reader.at_boundary()) continue;
      const Clock::time_point now = Clock::now();
      if (now - last_byte > options_.stall_timeout || now - message_start > options_.message_timeout) {
        const std::string what = "the peer stalled inside a message (" + std::to_string(reader.bytes_pending()) +
                                 " bytes still missing)";
        service_.report_framing_error(session_, protocol::ErrorKind::kTimeout, what);
        break;
      }
      continue;
    } catch (const protocol::ProtocolError& e) {
      if (!stop_.load()) spdlog::info("session {} ({}): {}", session_, peer_, e.what());
      break;
    }
    if (n == 0) {
      if (reader.at_boundary()) {
        spdlog::debug("session {} ({}): peer closed the connection", session_, peer_);
      } else {
        spdlog::warn("session {} ({}): peer closed the connection inside a message ({} bytes missing)", session_, peer_,
                     reader.bytes_pending());
      }
      break;
    }
    const Clock::time_point now = Clock::now();
    if (reader.at_boundary()) message_start = now;
    last_byte = now;
    try {
      reader.commit(n);
    } catch (const protocol::ProtocolError& e) {
      service_.report_framing_error(session_, framing_error_kind(e.what()), e.what());
      break;
    }
    while (auto frame = reader.take_frame()) service_.handle(session_, *frame);
  }
  service_.close_session(session_);
  {
    std::lock_guard lock(mutex_);
    no_more_input_ = true;
  }
  reader_done_.store(true);
  wake_.notify_one();
}

void Connection::write_loop() {
  for (;;) {
    OutgoingMessage message;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return !queue_.empty() || no_more_input_ || dropped_; });
      if (queue_.empty()) break;
      message = std::move(queue_.front());
      queue_.pop_front();
      queued_bytes_ -= message.wire.size();
    }
    try {
      protocol::send_message(stream_, message.wire, options_.send_timeout);
    } catch (const protocol::ProtocolError& e) {
      drop(std::string("sending failed: ") + e.what());
      break;
    }
  }
  // Everything queued was sent: wake the reader (it may still be polling) and finish.
  stop_.store(true);
  ::shutdown(fd_, SHUT_RDWR);
  writer_done_.store(true);
}

}  // namespace brainshift::server
