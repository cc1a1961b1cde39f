// Test helper: byte layouts written out by hand from the OpenIGTLink protocol documents.
//
// Expected is a tiny builder independent of protocol/byte_order.h (so a bug there cannot hide
// in both the code and its expectation): big-endian integers, IEEE-754 floats, zero-padded
// text fields. header() writes the 58-byte message header for a given body.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "protocol/crc64.h"

namespace brainshift::protocol::test {

struct Expected {
  std::vector<std::byte> b;

  Expected& be(std::uint64_t v, int n) {
    for (int i = n - 1; i >= 0; --i) b.push_back(std::byte((v >> (8 * i)) & 0xff));
    return *this;
  }
  Expected& u8(std::uint8_t v) { return be(v, 1); }
  Expected& u16(std::uint16_t v) { return be(v, 2); }
  Expected& u32(std::uint32_t v) { return be(v, 4); }
  Expected& u64(std::uint64_t v) { return be(v, 8); }
  Expected& f32(float v) { return be(std::bit_cast<std::uint32_t>(v), 4); }
  Expected& text(const std::string& s, std::size_t width) {
    for (std::size_t i = 0; i < width; ++i) b.push_back(std::byte(i < s.size() ? static_cast<unsigned char>(s[i]) : 0));
    return *this;
  }
  Expected& raw(const std::string& s) { return text(s, s.size()); }
  Expected& append(const std::vector<std::byte>& more) {
    b.insert(b.end(), more.begin(), more.end());
    return *this;
  }
};

// Header (header.md) followed by `body`.
inline std::vector<std::byte> message(std::uint16_t version, const std::string& type,
                                      const std::string& device, std::uint64_t timestamp,
                                      const std::vector<std::byte>& body) {
  Expected e;
  e.u16(version).text(type, 12).text(device, 20).u64(timestamp).u64(body.size()).u64(crc64(body));
  e.append(body);
  return e.b;
}

}  // namespace brainshift::protocol::test
