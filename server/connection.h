// Connection: one TCP peer of the daemon, as a Service session with two threads.
//
// The reader thread reads with short polls into a FrameReader (ReaderLimits: body sizes are
// checked before allocating, CRC64 verified) and hands each complete Frame to
// Service::handle, in order. It never waits on the writer, so a peer that only sends (a
// tracker, a US source) keeps streaming whatever the daemon sends it.
//
// The writer thread sends the session's outgoing messages (outbox.h): the reply lane first,
// then the stream lane in post order, switching only at message boundaries. A message of at
// least kGatedMessageBytes waits for its turn at the daemon's SendGate before it begins
// (send_gate.h), and a reply posted meanwhile goes first; a peer that takes no byte for
// SendGate::kHoldWhileStalled gives the turn back until it reads again. A peer that
// does not read is never closed for it: the writer waits on the socket for as long as the
// connection lives, and the queue stays bounded instead:
//   - a result set that has not begun to be sent is dropped when a newer one is posted
//     (the peer keeps the newest);
//   - each lane holds at most max_queued_messages small messages, dropping its oldest;
//   - when the writer can send again, a STATUS (device BRAINSHIFT, code OK, error name
//     "Dropped") says what was dropped, after the result set being sent, if any.
// Faults, each logged, each ending only this connection:
//   malformed header, CRC mismatch, body over the limit  -> STATUS error, then close
//   silence inside a message longer than stall_timeout, or a message not complete within
//   message_timeout (slow loris)                          -> STATUS Timeout, then close
//   peer closes inside a message, reset                   -> close
//   more than max_queued_bytes wait even after dropping   -> close
// On request_stop the writer sends what is queued, giving up on a peer that takes no byte
// for send_timeout.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "protocol/frame_reader.h"
#include "protocol/tcp_socket.h"
#include "server/outbox.h"
#include "server/send_gate.h"
#include "server/service.h"

namespace brainshift::server {

struct ConnectionOptions {
  protocol::ReaderLimits limits;
  std::chrono::milliseconds stall_timeout{10000};     // silence tolerated inside a message
  std::chrono::milliseconds message_timeout{300000};  // longest time for one whole message
  std::chrono::milliseconds send_timeout{10000};      // at stop: longest wait for the peer to take bytes
  std::uint64_t max_queued_bytes = 4ull << 30;        // results waiting for a slow peer, after dropping
  std::size_t max_queued_messages = 256;              // small messages per lane
  std::chrono::milliseconds poll_interval{100};       // how often the reader checks for stop
};

// The STATUS kind for a framing error of FrameReader (CRC -> kChecksum, size limit ->
// kTooLarge, anything else -> kInvalidInput), from its message.
protocol::ErrorKind framing_error_kind(const std::string& what);

class Connection : public Outbox, public std::enable_shared_from_this<Connection> {
 public:
  // `gate` is shared by all the daemon's connections and outlives them.
  Connection(Service& service, SendGate& gate, protocol::TcpStream stream, int fd, std::string peer,
             ConnectionOptions options);
  ~Connection() override;

  void start();
  // Stops reading, sends what is queued (each message bounded by send_timeout), closes.
  void request_stop();
  bool finished() const { return reader_done_.load() && writer_done_.load(); }
  void join();

  void post(OutgoingMessage message) override;

 private:
  // What the bounded queue dropped since the peer last took a message.
  struct Dropped {
    std::uint64_t result_sets = 0;
    std::uint64_t messages = 0;
    std::uint64_t bytes = 0;
    bool any() const { return messages > 0; }
  };

  void read_loop();
  void write_loop();
  void drop(const std::string& why);  // abandon the queue and wake both threads
  void drop_unsent_result_sets_locked(std::uint64_t newer_set);
  void bound_small_messages_locked(std::deque<OutgoingMessage>& lane);
  bool notice_due_locked() const;  // the Dropped STATUS goes next
  // The lane next_message_locked takes from; nullptr when the notice goes next or nothing waits.
  std::deque<OutgoingMessage>* next_lane_locked();
  bool next_is_gated_locked();
  std::optional<OutgoingMessage> next_message_locked();

  Service& service_;
  SendGate& gate_;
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
  std::deque<OutgoingMessage> reply_lane_;
  std::deque<OutgoingMessage> stream_lane_;
  std::uint64_t queued_bytes_ = 0;
  std::uint64_t sending_set_ = 0;  // result set of the last message taken by the writer
  Dropped dropped_since_sent_;
  bool no_more_input_ = false;
  bool dropped_ = false;
  std::thread reader_;
  std::thread writer_;
};

}  // namespace brainshift::server
