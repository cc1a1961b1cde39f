#include "protocol/crc64.h"

#include <array>

namespace brainshift::protocol {
namespace {

constexpr std::uint64_t kPoly = 0x42F0E1EBA9EA3693ull;
constexpr std::size_t kSlice = 16;  // bytes per step

// Not reflected: the register's most significant byte meets the next input byte.
// kTable[0][b] is the register after the byte b entered an empty register (the bytewise
// table); kTable[k][b] the register after b was followed by k zero bytes:
//   kTable[k][b] = kTable[0][kTable[k-1][b] >> 56] ^ (kTable[k-1][b] << 8).
using Tables = std::array<std::array<std::uint64_t, 256>, kSlice>;

constexpr Tables make_tables() {
  Tables t{};
  for (std::uint64_t b = 0; b < 256; ++b) {
    std::uint64_t r = b << 56;
    for (int bit = 0; bit < 8; ++bit) r = (r << 1) ^ ((r >> 63) ? kPoly : 0);
    t[0][b] = r;
  }
  for (std::size_t k = 1; k < kSlice; ++k) {
    for (std::size_t b = 0; b < 256; ++b) t[k][b] = t[0][t[k - 1][b] >> 56] ^ (t[k - 1][b] << 8);
  }
  return t;
}

constexpr Tables kTable = make_tables();

// The eight bytes at p as one big-endian number (p[0] most significant), on any host.
std::uint64_t load_be64(const std::byte* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | static_cast<std::uint8_t>(p[i]);
  return v;
}

}  // namespace

std::uint64_t crc64_update(std::uint64_t crc, std::span<const std::byte> data) {
  const std::byte* p = data.data();
  std::size_t n = data.size();
  // Sixteen bytes per step. The register is xored into the first eight (it is 64 bits, the
  // CRC of the bytes so far); the byte j of the step (j = 0 first) is then followed by
  // 15 - j more bytes, so it contributes kTable[15 - j] of its value.
  for (; n >= kSlice; p += kSlice, n -= kSlice) {
    const std::uint64_t hi = crc ^ load_be64(p), lo = load_be64(p + 8);
    crc = 0;
    for (int j = 0; j < 8; ++j) {
      const int shift = 56 - 8 * j;
      crc ^= kTable[15 - j][(hi >> shift) & 0xFF] ^ kTable[7 - j][(lo >> shift) & 0xFF];
    }
  }
  for (; n > 0; ++p, --n) crc = kTable[0][(crc >> 56) ^ static_cast<std::uint8_t>(*p)] ^ (crc << 8);
  return crc;
}

}  // namespace brainshift::protocol
