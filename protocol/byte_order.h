// Big-endian (network order) writing and bounds-checked reading of wire fields.
//
// OpenIGTLink puts every number big-endian on the wire (header.md "Byte Order"). ByteWriter
// appends fields to a byte vector; ByteReader walks a span and throws ProtocolError naming the
// field and the sizes whenever a read would pass the end, so a decoder never reads out of
// bounds whatever the input. Floats travel as the big-endian bytes of their IEEE-754 bits.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/error.h"

namespace brainshift::protocol {

class ByteWriter {
 public:
  explicit ByteWriter(std::vector<std::byte>& out) : out_(out) {}

  void u8(std::uint8_t v) { out_.push_back(std::byte{v}); }
  void u16(std::uint16_t v) { put_be(v, 2); }
  void u32(std::uint32_t v) { put_be(v, 4); }
  void u64(std::uint64_t v) { put_be(v, 8); }
  void i64(std::int64_t v) { put_be(static_cast<std::uint64_t>(v), 8); }
  void f32(float v) { u32(std::bit_cast<std::uint32_t>(v)); }
  void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
  void bytes(std::span<const std::byte> b) { out_.insert(out_.end(), b.begin(), b.end()); }
  void text(std::string_view s) {
    bytes(std::as_bytes(std::span<const char>(s.data(), s.size())));
  }
  // Writes `s` into a fixed field of `width` bytes, zero padded; the caller checked the length.
  void fixed_text(std::string_view s, std::size_t width) {
    text(s.substr(0, width));
    out_.insert(out_.end(), width - std::min(width, s.size()), std::byte{0});
  }

 private:
  void put_be(std::uint64_t v, int n) {
    for (int i = n - 1; i >= 0; --i) out_.push_back(std::byte(static_cast<std::uint8_t>(v >> (8 * i))));
  }
  std::vector<std::byte>& out_;
};

class ByteReader {
 public:
  // `what` names the structure being read, for error messages ("IMAGE header", "POLYDATA").
  ByteReader(std::span<const std::byte> in, std::string what) : in_(in), what_(std::move(what)) {}

  std::uint8_t u8(const char* field) { return static_cast<std::uint8_t>(take(1, field)[0]); }
  std::uint16_t u16(const char* field) { return static_cast<std::uint16_t>(get_be(2, field)); }
  std::uint32_t u32(const char* field) { return static_cast<std::uint32_t>(get_be(4, field)); }
  std::uint64_t u64(const char* field) { return get_be(8, field); }
  std::int64_t i64(const char* field) { return static_cast<std::int64_t>(get_be(8, field)); }
  float f32(const char* field) { return std::bit_cast<float>(u32(field)); }
  double f64(const char* field) { return std::bit_cast<double>(u64(field)); }
  std::span<const std::byte> take(std::size_t n, const char* field) {
    if (n > remaining()) {
      throw ProtocolError(what_ + ": field '" + field + "' needs " + std::to_string(n) +
                          " bytes at offset " + std::to_string(pos_) + " but only " +
                          std::to_string(remaining()) + " remain");
    }
    auto s = in_.subspan(pos_, n);
    pos_ += n;
    return s;
  }
  // A fixed-width text field: the characters before the first NUL.
  std::string fixed_text(std::size_t width, const char* field) {
    auto s = take(width, field);
    std::size_t n = 0;
    while (n < width && s[n] != std::byte{0}) ++n;
    return std::string(reinterpret_cast<const char*>(s.data()), n);
  }
  std::size_t remaining() const { return in_.size() - pos_; }
  std::size_t position() const { return pos_; }
  const std::string& what() const { return what_; }

 private:
  std::uint64_t get_be(int n, const char* field) {
    auto s = take(static_cast<std::size_t>(n), field);
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v = (v << 8) | static_cast<std::uint8_t>(s[static_cast<std::size_t>(i)]);
    return v;
  }
  std::span<const std::byte> in_;
  std::string what_;
  std::size_t pos_ = 0;
};

}  // namespace brainshift::protocol
