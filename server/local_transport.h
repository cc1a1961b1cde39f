// LocalTransport: a Service session without sockets, for `brainshift replay --offline`.
//
// send() parses the bytes with the same FrameReader as a network connection and calls
// Service::handle on the caller's thread; the session's Outbox queues every message the
// service posts (flattened to wire bytes, parsed back into Frames on receive), so offline
// replay runs exactly the daemon's dispatch, jobs and encoders.
#pragma once

#include <condition_variable>
#include <deque>
#include <memory>
#include <mutex>

#include "protocol/frame_reader.h"
#include "server/replay.h"
#include "server/service.h"

namespace brainshift::server {

class LocalTransport : public ReplayTransport {
 public:
  explicit LocalTransport(Service& service);
  ~LocalTransport() override;
  void send(std::span<const std::byte> message) override;
  std::optional<protocol::Frame> receive(std::chrono::milliseconds timeout) override;

 private:
  struct Queue : Outbox {
    void post(OutgoingMessage message) override;
    std::mutex mutex;
    std::condition_variable ready;
    std::deque<std::vector<std::byte>> messages;
  };
  Service& service_;
  std::shared_ptr<Queue> queue_;
  SessionId session_ = 0;
};

}  // namespace brainshift::server
