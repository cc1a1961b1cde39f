#include "server/local_transport.h"

#include "protocol/error.h"

namespace brainshift::server {
namespace {

protocol::Frame parse_one(std::span<const std::byte> bytes) {
  protocol::ReaderLimits limits;
  limits.max_bulk_body_bytes = ~0ull;
  protocol::FrameReader reader(limits);
  std::size_t used = 0;
  while (used < bytes.size() && !reader.has_frame()) used += reader.feed(bytes.subspan(used));
  if (!reader.has_frame() || used != bytes.size()) {
    throw protocol::ProtocolError("message of " + std::to_string(bytes.size()) + " bytes is not exactly one frame");
  }
  return *reader.take_frame();
}

}  // namespace

void LocalTransport::Queue::post(OutgoingMessage message) {
  {
    std::lock_guard lock(mutex);
    messages.push_back(message.wire.flatten());
  }
  ready.notify_one();
}

LocalTransport::LocalTransport(Service& service) : service_(service), queue_(std::make_shared<Queue>()) {
  session_ = service_.open_session(queue_, "in-process");
}

LocalTransport::~LocalTransport() { service_.close_session(session_); }

void LocalTransport::send(std::span<const std::byte> message) { service_.handle(session_, parse_one(message)); }

std::optional<protocol::Frame> LocalTransport::receive(std::chrono::milliseconds timeout) {
  std::vector<std::byte> bytes;
  {
    std::unique_lock lock(queue_->mutex);
    if (!queue_->ready.wait_for(lock, timeout, [&] { return !queue_->messages.empty(); })) return std::nullopt;
    bytes = std::move(queue_->messages.front());
    queue_->messages.pop_front();
  }
  return parse_one(bytes);
}

}  // namespace brainshift::server
