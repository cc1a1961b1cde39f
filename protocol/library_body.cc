#include "protocol/library_body.h"

#include <climits>
#include <cstring>

#include <igtlMessageHeader.h>

#include "protocol/error.h"

namespace brainshift::protocol {

void unpack_with_library(igtl::MessageBase& message, const Frame& frame) {
  const auto content = frame.content();
  if (content.size() > static_cast<std::size_t>(INT_MAX)) {
    throw ProtocolError(frame.header.type + " content of " + std::to_string(content.size()) +
                        " bytes is too large for the OpenIGTLink library");
  }
  Header v1 = frame.header;
  v1.version = HeaderVersion::kV1;
  v1.body_size = content.size();
  v1.crc = 0;
  const RawHeader raw = encode_header(v1);

  igtl::MessageHeader::Pointer header = igtl::MessageHeader::New();
  header->InitPack();
  std::memcpy(header->GetPackPointer(), raw.data(), raw.size());
  header->Unpack();
  message.SetMessageHeader(header);
  message.AllocatePack();
  if (!content.empty()) std::memcpy(message.GetPackBodyPointer(), content.data(), content.size());
  const int r = message.Unpack(0);
  if (!(r & igtl::MessageHeader::UNPACK_BODY)) {
    throw ProtocolError("OpenIGTLink library could not unpack the " +
                        std::to_string(content.size()) + "-byte " + frame.header.type +
                        " content of '" + frame.header.device_name + "'");
  }
}

std::vector<std::byte> packed_content(igtl::MessageBase& message) {
  message.Pack();
  const auto* body = static_cast<const std::byte*>(message.GetPackBodyPointer());
  return std::vector<std::byte>(body, body + message.GetPackBodySize());
}

}  // namespace brainshift::protocol
