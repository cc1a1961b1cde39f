// Outbox: where the daemon puts the messages for one connected peer.
//
// The service never writes to a socket itself: it posts encoded messages to the session's
// Outbox and returns, so neither a job nor another session ever waits on a slow peer. A
// network session (connection.h) sends them from its own writer thread; the in-process
// transport of `brainshift replay --offline` (local_transport.h) queues them for the replay
// driver. `keep_alive` owns whatever the WireMessage borrows (voxel data).
//
// Order (server/README.md, "Order of messages"): a message joins one of two lanes. Replies
// to the peer's own messages go ahead of queued stream messages, at message boundaries;
// stream messages (job STATUS, result sets) keep their post order. The messages of one
// result set share a nonzero `result_set` number: a transport may drop a whole set that it
// has not begun to send when a newer set arrives for a peer that is not reading.
#pragma once

#include <cstdint>
#include <memory>

#include "protocol/frame.h"

namespace brainshift::server {

enum class Lane {
  kReply,   // the answer to one of the peer's own messages (STATUS, RTS_*, command reply)
  kStream,  // job STATUS and result messages, in post order
};

struct OutgoingMessage {
  protocol::WireMessage wire;
  std::shared_ptr<const void> keep_alive;  // owner of the bytes wire.bulk points into
  Lane lane = Lane::kReply;
  std::uint64_t result_set = 0;  // nonzero: the result set this message belongs to
};

class Outbox {
 public:
  virtual ~Outbox() = default;
  // Never blocks on the peer.
  virtual void post(OutgoingMessage message) = 0;
};

}  // namespace brainshift::server
