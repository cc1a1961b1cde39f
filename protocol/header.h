// The 58-byte OpenIGTLink message header, versions 1 and 2 (header.md).
//
//   offset  0 uint16   V            header version: 1 (protocol 1-2) or 2 (protocol 3)
//   offset  2 char[12] TYPE         message type, zero padded ("IMAGE", "TRANSFORM", ...)
//   offset 14 char[20] DEVICE_NAME  zero padded; at most 20 bytes, no terminator needed
//   offset 34 uint64   TIME_STAMP   upper 32 bits seconds, lower 32 bits fraction / 2^32
//   offset 42 uint64   BODY_SIZE    bytes after the header (v2: extended header + content
//                                   + metadata)
//   offset 50 uint64   CRC64        of the whole body (v2: extended header and metadata too)
// All numbers big-endian. Type and device name must be printable ASCII.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace brainshift::protocol {

inline constexpr std::size_t kHeaderSize = 58;
inline constexpr std::size_t kTypeNameMaxBytes = 12;
inline constexpr std::size_t kDeviceNameMaxBytes = 20;

enum class HeaderVersion : std::uint16_t { kV1 = 1, kV2 = 2 };

struct Header {
  HeaderVersion version = HeaderVersion::kV1;
  std::string type;         // at most 12 bytes
  std::string device_name;  // at most 20 bytes
  std::uint64_t timestamp = 0;  // OpenIGTLink 32.32 fixed point seconds, 0 if unused
  std::uint64_t body_size = 0;  // bytes
  std::uint64_t crc = 0;
};

using RawHeader = std::array<std::byte, kHeaderSize>;

// Throws ProtocolError if the type or device name is too long, empty (type) or not printable.
void check_type_name(std::string_view type);
void check_device_name(std::string_view device_name);

RawHeader encode_header(const Header& header);
// Validates version, type and device name; does not check the body (see FrameReader).
Header decode_header(std::span<const std::byte, kHeaderSize> raw);

// Timestamp helpers: 32.32 fixed point <-> nanoseconds since the Unix epoch.
std::uint64_t timestamp_from_ns(std::int64_t ns_since_epoch);
std::int64_t timestamp_to_ns(std::uint64_t timestamp);

}  // namespace brainshift::protocol
