// Moving Frames and WireMessages over a TcpStream, with bounded waiting.
//
// receive_frame reads straight into the FrameReader's buffers (no intermediate copy, so a
// 200 MB IMAGE body lands once in memory). A peer that sends nothing for `idle` costs a
// TimeoutError; one that trickles bytes is cut off when the whole frame has not arrived
// within `frame` (a slow-loris cannot hold a thread forever). Returns nullopt when the peer
// closed the connection cleanly between messages; a close inside a message is an error.
#pragma once

#include <optional>

#include "protocol/frame_reader.h"
#include "protocol/tcp_socket.h"

namespace brainshift::protocol {

struct ReadTimeouts {
  Milliseconds idle{5000};    // longest silence tolerated, ms
  Milliseconds frame{60000};  // longest time for one whole message, ms
};

std::optional<Frame> receive_frame(TcpStream& stream, FrameReader& reader, ReadTimeouts timeouts);

// Sends the whole message; see TcpStream::write_all for `timeout` and `keep_waiting`.
void send_message(TcpStream& stream, const WireMessage& message, Milliseconds timeout,
                  const std::function<bool()>& keep_waiting = nullptr);

}  // namespace brainshift::protocol
