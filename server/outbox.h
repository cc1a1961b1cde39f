// Outbox: where the daemon puts the messages for one connected peer.
//
// The service never writes to a socket itself: it posts encoded messages to the session's
// Outbox and returns, so neither a job nor another session ever waits on a slow peer. A
// network session (connection.h) sends them from its own writer thread, in post order; the
// in-process transport of `brainshift replay --offline` (local_transport.h) queues them for
// the replay driver. `keep_alive` owns whatever the WireMessage borrows (voxel data).
#pragma once

#include <memory>

#include "protocol/frame.h"

namespace brainshift::server {

struct OutgoingMessage {
  protocol::WireMessage wire;
  std::shared_ptr<const void> keep_alive;  // owner of the bytes wire.bulk points into
};

class Outbox {
 public:
  virtual ~Outbox() = default;
  // Never blocks on the peer. A session that cannot keep up is closed by its transport.
  virtual void post(OutgoingMessage message) = 0;
};

}  // namespace brainshift::server
