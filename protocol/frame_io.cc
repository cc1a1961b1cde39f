#include "protocol/frame_io.h"

#include <algorithm>
#include <chrono>

namespace brainshift::protocol {

std::optional<Frame> receive_frame(TcpStream& stream, FrameReader& reader, ReadTimeouts timeouts) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + timeouts.frame;
  while (!reader.has_frame()) {
    const auto left = std::chrono::duration_cast<Milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) {
      throw TimeoutError("message not complete after " + std::to_string(timeouts.frame.count()) +
                         " ms (" + std::to_string(reader.bytes_pending()) + " bytes still missing)");
    }
    const std::size_t n = stream.read_some(reader.writable(), std::min(left, timeouts.idle));
    if (n == 0) {
      if (reader.at_boundary()) return std::nullopt;
      throw ProtocolError("peer closed the connection inside a message (" +
                          std::to_string(reader.bytes_pending()) + " bytes missing)");
    }
    reader.commit(n);
  }
  return reader.take_frame();
}

void send_message(TcpStream& stream, const WireMessage& message, Milliseconds timeout,
                  const std::function<bool()>& keep_waiting) {
  stream.write_all({message.head, message.bulk, message.tail}, timeout, keep_waiting);
}

}  // namespace brainshift::protocol
