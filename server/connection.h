// Connection: one TCP peer of the daemon, as a Service session with two threads.
//
// The reader thread reads with short polls into a FrameReader (ReaderLimits: body sizes are
// checked before allocating, CRC64 verified) and hands each complete Frame to
// Service::handle, in order. The writer thread sends the session's outgoing messages in
// post order, so writes to one peer are serialized and no job or other session ever waits
// on this socket. Faults, each logged, each ending only this connection:
//   malformed header, CRC mismatch, body over the limit  -> STATUS error, then close
//   silence inside a message longer than stall_timeout, or a message not complete within
//   message_timeout (slow loris)                          -> STATUS Timeout, then close
//   peer closes inside a message, reset                   -> close
//   peer accepts no byte for send_timeout, or more than max_queued_bytes wait for it -> close
// Silence between messages is normal (a console idles) and never closes a connection.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "protocol/frame_reader.h"
#include "protocol/tcp_socket.h"
#include "server/outbox.h"
#include "server/service.h"

namespace brainshift::server {

struct ConnectionOptions {
  protocol::ReaderLimits limits;
  std::chrono::milliseconds stall_timeout{10000};     // silence tolerated inside a message
  std::chrono::milliseconds message_timeout{300000};  // longest time for one whole message
  std::chrono::milliseconds send_timeout{10000};      // longest wait for the peer to take bytes
  std::uint64_t max_queued_bytes = 4ull << 30;        // results waiting for a slow peer
  std::chrono::milliseconds poll_interval{100};       // how often the reader checks for stop
};

// The STATUS kind for a framing error of FrameReader (CRC -> kChecksum, size limit ->
// kTooLarge, anything else -> kInvalidInput), from its message.
protocol::ErrorKind framing_error_kind(const std::string& what);

class Connection : public Outbox, public std::enable_shared_from_this<Connection> {
 public:
  Connection(Service& service, protocol::TcpStream stream, int fd, std::string peer, ConnectionOptions options);
  ~Connection() override;

  void start();
  // Stops reading, sends what is queued (each message bounded by send_timeout), closes.
  void request_stop();
  bool finished() const { return reader_done_.load() && writer_done_.load(); }
  void join();

  void post(OutgoingMessage message) override;

 private:
  void read_loop();
  void write_loop();
  void drop(const std::string& why);  // abandon the queue and wake both threads

  Service& service_;
  protocol::TcpStream stream_;
  const int fd_;
  const std::string peer_;
  const ConnectionOptions options_;
  SessionId session_ = 0;

  std::atomic<bool> stop_{false};
  std::atomic<bool> reader_done_{false};
  std::atomic<bool> writer_done_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<OutgoingMessage> queue_;
  std::uint64_t queued_bytes_ = 0;
  bool no_more_input_ = false;
  bool dropped_ = false;
  std::thread reader_;
  std::thread writer_;
};

}  // namespace brainshift::server
