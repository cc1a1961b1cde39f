#include "protocol/header.h"

#include <vector>

#include "protocol/byte_order.h"
#include "protocol/error.h"

namespace brainshift::protocol {
namespace {

void check_printable(std::string_view s, const char* what) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c > 0x7e) {
      throw ProtocolError(std::string(what) + " has a non-printable byte (value " +
                          std::to_string(c) + ") at position " + std::to_string(i));
    }
  }
}

}  // namespace

void check_type_name(std::string_view type) {
  if (type.empty()) throw ProtocolError("message type is empty");
  if (type.size() > kTypeNameMaxBytes) {
    throw ProtocolError("message type '" + std::string(type) + "' has " +
                        std::to_string(type.size()) + " bytes, more than 12");
  }
  check_printable(type, "message type");
}

void check_device_name(std::string_view device_name) {
  if (device_name.size() > kDeviceNameMaxBytes) {
    throw ProtocolError("device name '" + std::string(device_name) + "' has " +
                        std::to_string(device_name.size()) + " bytes, more than 20");
  }
  check_printable(device_name, "device name");
}

RawHeader encode_header(const Header& header) {
  check_type_name(header.type);
  check_device_name(header.device_name);
  std::vector<std::byte> out;
  out.reserve(kHeaderSize);
  ByteWriter w(out);
  w.u16(static_cast<std::uint16_t>(header.version));
  w.fixed_text(header.type, kTypeNameMaxBytes);
  w.fixed_text(header.device_name, kDeviceNameMaxBytes);
  w.u64(header.timestamp);
  w.u64(header.body_size);
  w.u64(header.crc);
  RawHeader raw;
  std::copy(out.begin(), out.end(), raw.begin());
  return raw;
}

Header decode_header(std::span<const std::byte, kHeaderSize> raw) {
  ByteReader r(raw, "message header");
  Header h;
  const std::uint16_t version = r.u16("V");
  if (version != 1 && version != 2) {
    throw ProtocolError("header version " + std::to_string(version) + " is not 1 or 2");
  }
  h.version = static_cast<HeaderVersion>(version);
  h.type = r.fixed_text(kTypeNameMaxBytes, "TYPE");
  h.device_name = r.fixed_text(kDeviceNameMaxBytes, "DEVICE_NAME");
  h.timestamp = r.u64("TIME_STAMP");
  h.body_size = r.u64("BODY_SIZE");
  h.crc = r.u64("CRC64");
  check_type_name(h.type);
  check_device_name(h.device_name);
  return h;
}

std::uint64_t timestamp_from_ns(std::int64_t ns_since_epoch) {
  const auto ns = static_cast<std::uint64_t>(ns_since_epoch < 0 ? 0 : ns_since_epoch);
  const std::uint64_t sec = ns / 1000000000u;
  const std::uint64_t rem_ns = ns % 1000000000u;
  const std::uint64_t frac = (rem_ns << 32) / 1000000000u;
  return (sec << 32) | frac;
}

std::int64_t timestamp_to_ns(std::uint64_t timestamp) {
  const std::uint64_t sec = timestamp >> 32;
  const std::uint64_t frac = timestamp & 0xffffffffu;
  return static_cast<std::int64_t>(sec * 1000000000u + ((frac * 1000000000u) >> 32));
}

}  // namespace brainshift::protocol
