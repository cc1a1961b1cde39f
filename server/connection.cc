#include "server/connection.h"

#include <spdlog/spdlog.h>
#include <sys/socket.h>

#include <algorithm>
#include <functional>
#include <utility>

#include "protocol/frame_io.h"
#include "protocol/status_codec.h"

namespace brainshift::server {
namespace {
using Clock = std::chrono::steady_clock;
}

protocol::ErrorKind framing_error_kind(const std::string& what) {
  if (what.find("CRC64") != std::string::npos) return protocol::ErrorKind::kChecksum;
  if (what.find("more than the limit") != std::string::npos) return protocol::ErrorKind::kTooLarge;
  return protocol::ErrorKind::kInvalidInput;
}

Connection::Connection(Service& service, SendGate& gate, protocol::TcpStream stream, int fd, std::string peer,
                       ConnectionOptions options)
    : service_(service), gate_(gate), stream_(std::move(stream)), fd_(fd), peer_(std::move(peer)), options_(options) {}

Connection::~Connection() {
  request_stop();
  join();
}

void Connection::start() {
  session_ = service_.open_session(shared_from_this(), peer_);
  reader_ = std::thread([this] { read_loop(); });
  writer_ = std::thread([this] { write_loop(); });
}

void Connection::request_stop() {
  stop_.store(true);
  gate_.poke();  // a writer waiting for its turn stops waiting
}

void Connection::join() {
  if (reader_.joinable()) reader_.join();
  if (writer_.joinable()) writer_.join();
}

void Connection::post(OutgoingMessage message) {
  const bool reply = message.lane == Lane::kReply;
  {
    std::lock_guard lock(mutex_);
    if (dropped_) return;
    if (message.result_set != 0) drop_unsent_result_sets_locked(message.result_set);
    queued_bytes_ += message.wire.size();
    if (queued_bytes_ > options_.max_queued_bytes) {
      reply_lane_.clear();
      stream_lane_.clear();
      dropped_ = true;
      spdlog::warn("session {} ({}): more than {} bytes wait for the peer; dropping the connection", session_, peer_,
                   options_.max_queued_bytes);
      ::shutdown(fd_, SHUT_RDWR);
    } else {
      std::deque<OutgoingMessage>& lane = message.lane == Lane::kReply ? reply_lane_ : stream_lane_;
      const bool small = message.result_set == 0;
      lane.push_back(std::move(message));
      if (small) bound_small_messages_locked(lane);
    }
  }
  wake_.notify_one();
  if (reply) gate_.poke();  // a writer waiting for its turn sends the reply first
}

void Connection::drop_unsent_result_sets_locked(std::uint64_t newer_set) {
  std::uint64_t last_dropped = 0;
  std::erase_if(stream_lane_, [&](const OutgoingMessage& m) {
    if (m.result_set == 0 || m.result_set == newer_set || m.result_set == sending_set_) return false;
    if (m.result_set != last_dropped) ++dropped_since_sent_.result_sets;
    last_dropped = m.result_set;
    ++dropped_since_sent_.messages;
    dropped_since_sent_.bytes += m.wire.size();
    queued_bytes_ -= m.wire.size();
    return true;
  });
  if (last_dropped != 0) {
    spdlog::info("session {} ({}): the peer is not reading; an unsent older result set gives way to a newer one",
                 session_, peer_);
  }
}

void Connection::bound_small_messages_locked(std::deque<OutgoingMessage>& lane) {
  const auto small = [](const OutgoingMessage& m) { return m.result_set == 0; };
  if (static_cast<std::size_t>(std::count_if(lane.begin(), lane.end(), small)) <= options_.max_queued_messages) return;
  const auto oldest = std::find_if(lane.begin(), lane.end(), small);
  ++dropped_since_sent_.messages;
  dropped_since_sent_.bytes += oldest->wire.size();
  queued_bytes_ -= oldest->wire.size();
  lane.erase(oldest);
}

bool Connection::notice_due_locked() const {
  // The notice waits for the end of the result set being sent (a set is never split).
  const bool inside_set = !stream_lane_.empty() && stream_lane_.front().result_set != 0 &&
                          stream_lane_.front().result_set == sending_set_;
  return dropped_since_sent_.any() && !inside_set;
}

std::deque<OutgoingMessage>* Connection::next_lane_locked() {
  if (notice_due_locked()) return nullptr;
  std::deque<OutgoingMessage>& lane = reply_lane_.empty() ? stream_lane_ : reply_lane_;
  return lane.empty() ? nullptr : &lane;
}

bool Connection::next_is_gated_locked() {
  const std::deque<OutgoingMessage>* lane = dropped_ ? nullptr : next_lane_locked();
  return lane && lane->front().wire.size() >= kGatedMessageBytes;
}

std::optional<OutgoingMessage> Connection::next_message_locked() {
  if (dropped_) return std::nullopt;
  if (notice_due_locked()) {
    const Dropped d = std::exchange(dropped_since_sent_, Dropped{});
    protocol::Status status = protocol::status_for(
        protocol::ErrorKind::kOk, "while this peer was not reading, " + std::to_string(d.messages) + " queued message(s) (" +
                                      std::to_string(d.bytes) + " bytes) were dropped, of which " +
                                      std::to_string(d.result_sets) + " whole result set(s); the newest result set is kept");
    status.error_name = "Dropped";
    const protocol::Envelope env{protocol::HeaderVersion::kV1, "BRAINSHIFT", 0, 0, {}};
    return OutgoingMessage{protocol::encode_status(status, env), nullptr};
  }
  std::deque<OutgoingMessage>* lane = next_lane_locked();
  if (!lane) return std::nullopt;
  OutgoingMessage message = std::move(lane->front());
  lane->pop_front();
  queued_bytes_ -= message.wire.size();
  if (message.result_set != 0) sending_set_ = message.result_set;
  return message;
}

void Connection::drop(const std::string& why) {
  {
    std::lock_guard lock(mutex_);
    if (!dropped_) spdlog::warn("session {} ({}): {}; connection dropped", session_, peer_, why);
    dropped_ = true;
    reply_lane_.clear();
    stream_lane_.clear();
  }
  stop_.store(true);
  ::shutdown(fd_, SHUT_RDWR);
  wake_.notify_one();
  gate_.poke();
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
  // Waits on a peer that takes no byte for as long as the connection lives; once a stop is
  // requested, for at most send_timeout.
  std::optional<Clock::time_point> stop_seen;
  const auto keep_waiting = [&] {
    if (!stop_.load()) return true;
    if (!stop_seen) stop_seen = Clock::now();
    return Clock::now() - *stop_seen < options_.send_timeout;
  };
  // This writer's place and turn at the gate (send_gate.h), both given back on every way out.
  struct Turn {
    SendGate& gate;
    std::optional<SendGate::Place> place;
    bool held = false;
    void wait(const std::function<bool()>& give_up, bool in_flight = false) {
      if (!place) place = in_flight ? gate.join_line_first() : gate.join_line();
      held = gate.wait_turn(*place, give_up);
      if (held) place.reset();
    }
    void give_back() {
      if (held) gate.release();
      held = false;
    }
    ~Turn() {
      give_back();
      if (place) gate.leave_line(*place);
    }
  } turn{gate_, std::nullopt, false};
  const auto reply_waiting = [&] {
    std::lock_guard lock(mutex_);
    return !reply_lane_.empty() || dropped_;
  };
  // While the holder's peer takes no bytes: the gate goes back until the peer reads again.
  const auto wait_off_gate = [&] {
    if (!keep_waiting()) return false;
    turn.give_back();
    while (!stream_.wait_writable(options_.poll_interval)) {
      if (!keep_waiting()) return false;
    }
    if (!stop_.load()) turn.wait([&] { return stop_.load(); }, /*in_flight=*/true);
    return true;
  };
  for (;;) {
    std::optional<OutgoingMessage> message;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] {
        return !reply_lane_.empty() || !stream_lane_.empty() || dropped_since_sent_.any() || no_more_input_ || dropped_;
      });
      // Stopping, the queue goes out without turns (each message bounded by send_timeout).
      if (!turn.held && !stop_.load() && next_is_gated_locked()) {
        lock.unlock();
        turn.wait([&] { return stop_.load() || reply_waiting(); });
        continue;  // with the turn, or to send the reply that came first
      }
      message = next_message_locked();
      if (!message) break;
    }
    try {
      if (turn.held) {
        protocol::send_message(stream_, message->wire, SendGate::kHoldWhileStalled, wait_off_gate);
      } else {
        protocol::send_message(stream_, message->wire, options_.poll_interval, keep_waiting);
      }
    } catch (const protocol::ProtocolError& e) {
      drop(std::string("sending failed: ") + e.what());
      break;
    }
    if (message->wire.size() >= kGatedMessageBytes) turn.give_back();
  }
  // Everything queued was sent: wake the reader (it may still be polling) and finish.
  stop_.store(true);
  ::shutdown(fd_, SHUT_RDWR);
  writer_done_.store(true);
}

}  // namespace brainshift::server
