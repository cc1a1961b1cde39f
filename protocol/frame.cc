#include "protocol/frame.h"

#include "protocol/byte_order.h"
#include "protocol/crc64.h"
#include "protocol/error.h"

namespace brainshift::protocol {

void parse_body_layout(Frame& frame) {
  const std::uint64_t body_size = frame.body.size();
  frame.message_id = 0;
  frame.metadata.clear();
  if (frame.header.version == HeaderVersion::kV1) {
    frame.content_offset = 0;
    frame.content_size = frame.body.size();
    return;
  }
  const std::string what = frame.header.type + " v2 body";
  ByteReader ext(frame.body, what + " extended header");
  const std::uint64_t ext_size = ext.u16("EXT_HEADER_SIZE");
  const std::uint64_t meta_header_size = ext.u16("METADATA_HEADER_SIZE");
  const std::uint64_t meta_size = ext.u32("METADATA_SIZE");
  frame.message_id = ext.u32("MSG_ID");
  if (ext_size < kExtendedHeaderSize) {
    throw ProtocolError(what + ": extended header size " + std::to_string(ext_size) +
                        " is less than 12");
  }
  if (ext_size + meta_header_size + meta_size > body_size) {
    throw ProtocolError(what + ": extended header " + std::to_string(ext_size) +
                        " + metadata header " + std::to_string(meta_header_size) +
                        " + metadata " + std::to_string(meta_size) +
                        " bytes exceed the body size " + std::to_string(body_size));
  }
  frame.content_offset = static_cast<std::size_t>(ext_size);
  frame.content_size = static_cast<std::size_t>(body_size - ext_size - meta_header_size - meta_size);

  if (meta_header_size == 0) {
    if (meta_size != 0) {
      throw ProtocolError(what + ": metadata size " + std::to_string(meta_size) +
                          " without a metadata header");
    }
    return;
  }
  const auto meta_start = std::span<const std::byte>(frame.body).subspan(
      frame.content_offset + frame.content_size);
  ByteReader index(meta_start.first(static_cast<std::size_t>(meta_header_size)), what + " metadata header");
  const std::uint64_t count = index.u16("INDEX_COUNT");
  if (2 + 8 * count != meta_header_size) {
    throw ProtocolError(what + ": metadata header size " + std::to_string(meta_header_size) +
                        " does not match " + std::to_string(count) + " entries (2 + 8 * count)");
  }
  struct Sizes { std::uint16_t key, encoding; std::uint32_t value; };
  std::vector<Sizes> sizes(static_cast<std::size_t>(count));
  std::uint64_t total = 0;
  for (auto& s : sizes) {
    s.key = index.u16("KEY_SIZE");
    s.encoding = index.u16("VALUE_ENCODING");
    s.value = index.u32("VALUE_SIZE");
    total += std::uint64_t{s.key} + s.value;
  }
  if (total != meta_size) {
    throw ProtocolError(what + ": metadata entries hold " + std::to_string(total) +
                        " bytes but METADATA_SIZE says " + std::to_string(meta_size));
  }
  ByteReader values(meta_start.subspan(static_cast<std::size_t>(meta_header_size)), what + " metadata");
  for (const auto& s : sizes) {
    MetadataEntry e;
    auto key = values.take(s.key, "key");
    auto value = values.take(s.value, "value");
    e.key.assign(reinterpret_cast<const char*>(key.data()), key.size());
    e.value.assign(reinterpret_cast<const char*>(value.data()), value.size());
    e.value_encoding = s.encoding;
    frame.metadata.push_back(std::move(e));
  }
}

std::vector<std::byte> WireMessage::flatten() const {
  std::vector<std::byte> out;
  out.reserve(static_cast<std::size_t>(size()));
  out.insert(out.end(), head.begin(), head.end());
  out.insert(out.end(), bulk.begin(), bulk.end());
  out.insert(out.end(), tail.begin(), tail.end());
  return out;
}

WireMessage encode_message(std::string_view type, const Envelope& envelope,
                           std::span<const std::byte> content_head,
                           std::span<const std::byte> content_bulk) {
  Header header;
  header.version = envelope.version;
  header.type = std::string(type);
  header.device_name = envelope.device_name;
  header.timestamp = envelope.timestamp;
  check_type_name(header.type);
  check_device_name(header.device_name);

  WireMessage msg;
  msg.head.resize(kHeaderSize);
  msg.bulk = content_bulk;
  if (envelope.version == HeaderVersion::kV1) {
    if (!envelope.metadata.empty()) {
      throw ProtocolError("message '" + header.device_name + "' of type " + header.type +
                          " has " + std::to_string(envelope.metadata.size()) +
                          " metadata entries but header v1 cannot carry metadata");
    }
    msg.head.insert(msg.head.end(), content_head.begin(), content_head.end());
  } else {
    if (envelope.metadata.size() > 0xffff) {
      throw ProtocolError(std::to_string(envelope.metadata.size()) + " metadata entries, more than 65535");
    }
    std::uint64_t meta_size = 0;
    for (const auto& e : envelope.metadata) {
      if (e.key.size() > 0xffff || e.value.size() > 0xffffffffu) {
        throw ProtocolError("metadata key '" + e.key.substr(0, 40) + "' or its value is too long");
      }
      meta_size += e.key.size() + e.value.size();
    }
    if (meta_size > 0xffffffffu) throw ProtocolError("metadata of " + std::to_string(meta_size) + " bytes exceeds 4 GiB");
    const std::uint16_t meta_header_size =
        envelope.metadata.empty() ? 0 : static_cast<std::uint16_t>(2 + 8 * envelope.metadata.size());
    ByteWriter h(msg.head);
    h.u16(static_cast<std::uint16_t>(kExtendedHeaderSize));
    h.u16(meta_header_size);
    h.u32(static_cast<std::uint32_t>(meta_size));
    h.u32(envelope.message_id);
    h.bytes(content_head);
    if (!envelope.metadata.empty()) {
      ByteWriter t(msg.tail);
      t.u16(static_cast<std::uint16_t>(envelope.metadata.size()));
      for (const auto& e : envelope.metadata) {
        t.u16(static_cast<std::uint16_t>(e.key.size()));
        t.u16(e.value_encoding);
        t.u32(static_cast<std::uint32_t>(e.value.size()));
      }
      for (const auto& e : envelope.metadata) {
        t.text(e.key);
        t.text(e.value);
      }
    }
  }
  const auto head_body = std::span<const std::byte>(msg.head).subspan(kHeaderSize);
  header.body_size = head_body.size() + msg.bulk.size() + msg.tail.size();
  header.crc = crc64_update(crc64_update(crc64(head_body), msg.bulk), msg.tail);
  const RawHeader raw = encode_header(header);
  std::copy(raw.begin(), raw.end(), msg.head.begin());
  return msg;
}

}  // namespace brainshift::protocol
