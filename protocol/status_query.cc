#include "protocol/status_query.h"

#include <algorithm>
#include <chrono>

#include "protocol/frame_io.h"
#include "protocol/query_codec.h"

namespace brainshift::protocol {

Status query_status(const std::string& ipv4, std::uint16_t port, Milliseconds timeout, const std::string& device) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + timeout;
  const auto left = [&] {
    return std::max(Milliseconds(1), std::chrono::duration_cast<Milliseconds>(deadline - Clock::now()));
  };
  TcpStream stream = TcpStream::connect(ipv4, port, timeout);
  send_message(stream, encode_query("GET_STATUS", Envelope{HeaderVersion::kV1, device, 0, 0, {}}), left());
  FrameReader reader;
  for (;;) {
    const Milliseconds wait = left();
    const auto frame = receive_frame(stream, reader, ReadTimeouts{wait, wait});
    if (!frame) throw ProtocolError("the daemon closed the connection without answering");
    const std::string& from = frame->header.device_name;
    if (frame->header.type == "STATUS" && (from == device || from == "BRAINSHIFT")) return decode_status(*frame);
  }
}

}  // namespace brainshift::protocol
