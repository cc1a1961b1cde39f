#include "protocol/string_codec.h"

#include <igtlStringMessage.h>

#include "protocol/byte_order.h"
#include "protocol/error.h"
#include "protocol/library_body.h"

namespace brainshift::protocol {

WireMessage encode_string(const Text& text, const Envelope& envelope) {
  if (text.text.size() > 0xffff) {
    throw ProtocolError("STRING '" + envelope.device_name + "': text of " +
                        std::to_string(text.text.size()) + " bytes, more than 65535");
  }
  igtl::StringMessage::Pointer msg = igtl::StringMessage::New();
  msg->SetEncoding(text.encoding);
  msg->SetString(text.text.c_str());
  return encode_message("STRING", envelope, packed_content(*msg));
}

Text decode_string(const Frame& frame) {
  ByteReader r(frame.content(), "STRING '" + frame.header.device_name + "'");
  r.u16("ENCODING");
  const std::uint16_t length = r.u16("LENGTH");
  if (r.remaining() != length) {
    throw ProtocolError(r.what() + ": LENGTH says " + std::to_string(length) + " bytes but " +
                        std::to_string(r.remaining()) + " follow");
  }
  igtl::StringMessage::Pointer msg = igtl::StringMessage::New();
  unpack_with_library(*msg, frame);
  Text t;
  t.encoding = msg->GetEncoding();
  t.text = msg->GetString();
  if (t.text.size() != length) {
    throw ProtocolError(r.what() + ": text has a NUL byte at position " +
                        std::to_string(t.text.size()) + " of " + std::to_string(length));
  }
  return t;
}

}  // namespace brainshift::protocol
