// One OpenIGTLink message on the wire: a received Frame, or an outgoing WireMessage.
//
// Header v1 body = content. Header v2 body, as the reference library packs it (DESIGN.md §7):
//   extended header, 12 bytes: uint16 ext_header_size (= 12), uint16 metadata_header_size
//     (= 2 + 8 * entries, or 0 without metadata), uint32 metadata_size (key and value bytes
//     only), uint32 message_id; a larger ext_header_size is accepted and its extra bytes skipped
//   content: body_size - ext_header_size - metadata_header_size - metadata_size bytes
//   metadata header: uint16 entry count, then per entry uint16 key size, uint16 value
//     encoding (IANA MIBenum, 3 = US-ASCII, 106 = UTF-8), uint32 value size
//   metadata: key0 value0 key1 value1 ...
// The CRC64 in the header covers the whole body in both versions. Each peer is answered in the
// header version it used (answer_version).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "protocol/header.h"

namespace brainshift::protocol {

inline constexpr std::size_t kExtendedHeaderSize = 12;

struct MetadataEntry {
  std::string key;
  std::uint16_t value_encoding = 3;  // IANA MIBenum; 3 = US-ASCII
  std::string value;
  bool operator==(const MetadataEntry&) const = default;
};

// A received message. `body` holds the body exactly as received (never copied again);
// content() views the part a message decoder reads.
struct Frame {
  RawHeader raw_header{};
  Header header;
  std::vector<std::byte> body;
  std::size_t content_offset = 0;  // bytes into body
  std::size_t content_size = 0;    // bytes
  std::uint32_t message_id = 0;    // v2 only
  std::vector<MetadataEntry> metadata;  // v2 only

  std::span<const std::byte> content() const {
    return std::span<const std::byte>(body).subspan(content_offset, content_size);
  }
};

// Splits a complete body according to header.version (v2: extended header, metadata) and
// fills content_offset, content_size, message_id and metadata. Throws ProtocolError naming
// the inconsistent size. Does not check the CRC (FrameReader does).
void parse_body_layout(Frame& frame);

// What the sender chooses about an outgoing message besides its content.
struct Envelope {
  HeaderVersion version = HeaderVersion::kV1;
  std::string device_name;
  std::uint64_t timestamp = 0;
  std::uint32_t message_id = 0;         // v2 only
  std::vector<MetadataEntry> metadata;  // v2 only; must be empty for v1
};

// An encoded message in three pieces, sent in this order with one gather write:
// `head` (header, extended header, leading content), `bulk` (borrowed content such as voxel
// data, not owned: it must outlive the WireMessage), `tail` (trailing content, metadata).
struct WireMessage {
  std::vector<std::byte> head;
  std::span<const std::byte> bulk;
  std::vector<std::byte> tail;

  std::uint64_t size() const { return head.size() + bulk.size() + tail.size(); }
  std::vector<std::byte> flatten() const;
};

// Frames `content_head` followed by `content_bulk` as one message of `type`; computes body
// size and CRC. Throws ProtocolError for a bad type or device name or v1 with metadata.
WireMessage encode_message(std::string_view type, const Envelope& envelope,
                           std::span<const std::byte> content_head,
                           std::span<const std::byte> content_bulk = {});

// The header version to answer `request` in: the version the peer spoke.
inline HeaderVersion answer_version(const Frame& request) { return request.header.version; }

}  // namespace brainshift::protocol
