// libFuzzer target over the framing and every message decoder (clang, -DBRAINSHIFT_FUZZ=ON).
//
// Input byte 0 picks the mode:
//   0  byte stream into FrameReader with CRC checking, fed in pieces of (byte 1 + 1) bytes;
//      every completed frame decoded with decode_message
//   1  the same with CRC checking off, so mutations reach the decoders behind the checksum
//   2  the rest is the content of one message whose type is supported_types()[byte 1 % N],
//      as header v1 and, wrapped in an extended header, as v2
//   3  the rest is a session recording, read record by record, each message decoded
// ProtocolError is the expected rejection; anything else (a crash, a sanitizer report, another
// exception escaping) is a finding.
#include <cstddef>
#include <cstdint>
#include <sstream>

#include "protocol/error.h"
#include "protocol/frame_reader.h"
#include "protocol/message.h"
#include "protocol/recording_reader.h"

namespace bp = brainshift::protocol;

namespace {

bp::ReaderLimits fuzz_limits(bool crc) {
  bp::ReaderLimits l;
  l.max_bulk_body_bytes = 1 << 20;
  l.max_control_body_bytes = 1 << 16;
  l.verify_crc = crc;
  return l;
}

void decode_all(bp::FrameReader& reader) {
  while (auto f = reader.take_frame()) {
    try {
      bp::decode_message(*f);
      (void)bp::as_command_request(*f);
    } catch (const bp::ProtocolError&) {
    }
  }
}

void stream_mode(std::span<const std::byte> data, std::size_t piece, bool crc) {
  bp::FrameReader reader(fuzz_limits(crc));
  try {
    std::size_t pos = 0;
    while (pos < data.size()) {
      const std::size_t n = std::min(piece, data.size() - pos);
      std::size_t used = 0;
      while (used < n) {
        used += reader.feed(data.subspan(pos + used, n - used));
        decode_all(reader);
      }
      pos += n;
    }
  } catch (const bp::ProtocolError&) {
  }
}

void content_mode(std::span<const std::byte> content, std::uint8_t selector) {
  const auto types = bp::supported_types();
  for (auto version : {bp::HeaderVersion::kV1, bp::HeaderVersion::kV2}) {
    bp::Frame f;
    f.header.version = version;
    f.header.type = types[selector % types.size()];
    f.header.device_name = selector & 0x80 ? "CMD_7" : "Fuzz";
    if (version == bp::HeaderVersion::kV1) {
      f.body.assign(content.begin(), content.end());
    } else {
      f.body = {std::byte{0}, std::byte{12}, std::byte{0}, std::byte{0}, std::byte{0}, std::byte{0},
                std::byte{0}, std::byte{0}, std::byte{0}, std::byte{0}, std::byte{0}, std::byte{1}};
      f.body.insert(f.body.end(), content.begin(), content.end());
    }
    try {
      bp::parse_body_layout(f);
      bp::decode_message(f);
      (void)bp::as_command_request(f);
    } catch (const bp::ProtocolError&) {
    }
  }
}

void recording_mode(std::span<const std::byte> data) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data.data()), data.size()));
  try {
    bp::RecordingReader reader(in, 1 << 20);
    while (auto rec = reader.next()) {
      try {
        bp::decode_message(bp::frame_of(*rec, fuzz_limits(false)));
      } catch (const bp::ProtocolError&) {
      }
    }
  } catch (const bp::ProtocolError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const auto bytes = std::as_bytes(std::span<const std::uint8_t>(data, size));
  const auto rest = bytes.subspan(2);
  switch (data[0] % 4) {
    case 0: stream_mode(rest, std::size_t{data[1]} + 1, true); break;
    case 1: stream_mode(rest, std::size_t{data[1]} + 1, false); break;
    case 2: content_mode(rest, data[1]); break;
    default: recording_mode(bytes.subspan(1)); break;
  }
  return 0;
}
