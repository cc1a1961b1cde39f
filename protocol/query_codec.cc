#include "protocol/query_codec.h"

#include <igtlCapabilityMessage.h>

#include "protocol/error.h"
#include "protocol/library_body.h"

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
  for (const auto& t : types) check_type_name(t);
  igtl::CapabilityMessage::Pointer msg = igtl::CapabilityMessage::New();
  msg->SetTypes(types);
  return encode_message("CAPABILITY", envelope, packed_content(*msg));
}

std::vector<std::string> decode_capability(const Frame& frame) {
  if (frame.content_size % kTypeNameMaxBytes != 0) {
    throw ProtocolError("CAPABILITY '" + frame.header.device_name + "': content of " +
                        std::to_string(frame.content_size) + " bytes is not a multiple of 12");
  }
  igtl::CapabilityMessage::Pointer msg = igtl::CapabilityMessage::New();
  if (frame.content_size > 0) unpack_with_library(*msg, frame);
  std::vector<std::string> types;
  for (const auto& t : msg->GetTypes()) {
    std::string name = t.substr(0, std::min(t.find('\0'), kTypeNameMaxBytes));
    check_type_name(name);
    types.push_back(std::move(name));
  }
  return types;
}

}  // namespace brainshift::protocol
