// Handing message content to the OpenIGTLink 1.11 message classes, and taking it back.
//
// The library reads v1 messages only, so a v2 frame's extended header and metadata must be
// stripped first: unpack_with_library() gives the class a synthesized v1 header whose body
// is exactly frame.content(), and unpacks with the library's CRC check off (FrameReader
// checked the real CRC over the whole body). Callers validate the content size the class
// will trust before calling (the 1.11 classes do not bound-check every field).
// packed_content() packs a class and returns its body bytes, ready for encode_message().
#pragma once

#include <cstddef>
#include <vector>

#include <igtlMessageBase.h>

#include "protocol/frame.h"

namespace brainshift::protocol {

// Throws ProtocolError if the library rejects the content.
void unpack_with_library(igtl::MessageBase& message, const Frame& frame);

std::vector<std::byte> packed_content(igtl::MessageBase& message);

}  // namespace brainshift::protocol
