// STRING <-> Text (string.md), body packed and unpacked by igtl::StringMessage.
//
// Content: uint16 ENCODING (IANA MIBenum, 3 = US-ASCII, 106 = UTF-8), uint16 LENGTH, then
// LENGTH bytes of text, no terminator. A LENGTH that disagrees with the content size is
// refused. Texts longer than 65535 bytes cannot be sent.
#pragma once

#include <cstdint>
#include <string>

#include "protocol/frame.h"

namespace brainshift::protocol {

struct Text {
  std::uint16_t encoding = 3;  // IANA MIBenum
  std::string text;
};

WireMessage encode_string(const Text& text, const Envelope& envelope);
Text decode_string(const Frame& frame);

}  // namespace brainshift::protocol
