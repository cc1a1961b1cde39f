// Queries and capabilities: GET_STATUS, GET_CAPABIL and CAPABILITY (query.md, capability.md).
//
// GET_STATUS and GET_CAPABIL have empty content; any content is refused. The answer to
// GET_STATUS is a STATUS (status_codec.h) and to GET_CAPABIL a CAPABILITY whose content is
// N type names of 12 bytes each, zero padded. Packed and read here, not by
// igtl::CapabilityMessage: the 1.11 class leaks its igtl_capability_info on every pack and
// unpack (LeakSanitizer). Each type name is checked like a header type (1..12 printable bytes).
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "protocol/frame.h"

namespace brainshift::protocol {

// `type` is "GET_STATUS" or "GET_CAPABIL" (or any other header-only query).
WireMessage encode_query(std::string_view type, const Envelope& envelope);
// Throws unless the frame has the given query type and empty content.
void decode_query(const Frame& frame, std::string_view type);

WireMessage encode_capability(const std::vector<std::string>& types, const Envelope& envelope);
std::vector<std::string> decode_capability(const Frame& frame);

}  // namespace brainshift::protocol
