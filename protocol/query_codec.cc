#include "protocol/query_codec.h"

#include "protocol/byte_order.h"
#include "protocol/error.h"

namespace brainshift::protocol {

WireMessage encode_query(std::string_view type, const Envelope& envelope) {
  return encode_message(type, envelope, {});
}

void decode_query(const Frame& frame, std::string_view type) {
  if (frame.header.type != type) {
    throw ProtocolError("expected a " + std::string(type) + " query, got " + frame.header.type);
  }
  if (frame.content_size != 0) {
    throw ProtocolError(frame.header.type + " '" + frame.header.device_name + "' has " +
                        std::to_string(frame.content_size) + " content bytes, expected none");
  }
}

WireMessage encode_capability(const std::vector<std::string>& types, const Envelope& envelope) {
  std::vector<std::byte> content;
  ByteWriter w(content);
  for (const auto& t : types) {
    check_type_name(t);
    w.fixed_text(t, kTypeNameMaxBytes);
  }
  return encode_message("CAPABILITY", envelope, content);
}

std::vector<std::string> decode_capability(const Frame& frame) {
  if (frame.content_size % kTypeNameMaxBytes != 0) {
    throw ProtocolError("CAPABILITY '" + frame.header.device_name + "': content of " +
                        std::to_string(frame.content_size) + " bytes is not a multiple of 12");
  }
  ByteReader r(frame.content(), "CAPABILITY '" + frame.header.device_name + "'");
  std::vector<std::string> types;
  while (r.remaining() > 0) {
    std::string name = r.fixed_text(kTypeNameMaxBytes, "TYPE_NAME");
    check_type_name(name);
    types.push_back(std::move(name));
  }
  return types;
}

}  // namespace brainshift::protocol
