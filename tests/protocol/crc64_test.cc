#include <catch2/catch.hpp>

#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include <igtl_util.h>

#include "protocol/crc64.h"

using namespace brainshift::protocol;

namespace {

// The reference: the OpenIGTLink library's bytewise CRC-64 (its signature takes a non-const
// pointer; it only reads the data).
std::uint64_t library_crc64(std::span<const std::byte> data, std::uint64_t crc = 0) {
  if (data.empty()) return crc;
  auto* p = const_cast<unsigned char*>(reinterpret_cast<const unsigned char*>(data.data()));
  return ::crc64(p, data.size(), crc);
}

std::vector<std::byte> random_bytes(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<std::byte> b(n);
  for (auto& x : b) x = std::byte(static_cast<unsigned char>(rng()));
  return b;
}

}  // namespace

TEST_CASE("crc64 matches the ECMA-182 check value and continues over pieces", "[crc64]") {
  const std::string s = "123456789";
  const auto b = std::as_bytes(std::span<const char>(s.data(), s.size()));
  CHECK(crc64(b) == 0x6C40DF5F0B497347ull);
  CHECK(crc64_update(crc64(b.first(4)), b.subspan(4)) == 0x6C40DF5F0B497347ull);
  CHECK(library_crc64(b) == 0x6C40DF5F0B497347ull);
}

TEST_CASE("crc64 equals the library's on every length 0..100 at every offset 0..15", "[crc64]") {
  // Lengths across several 16-byte steps and their tails; offsets that misalign the loads.
  const auto buffer = random_bytes(116, 1);
  const std::span<const std::byte> all(buffer);
  for (std::size_t offset = 0; offset < 16; ++offset) {
    for (std::size_t length = 0; length <= 100; ++length) {
      CAPTURE(offset, length);
      REQUIRE(crc64(all.subspan(offset, length)) == library_crc64(all.subspan(offset, length)));
    }
  }
}

TEST_CASE("crc64 equals the library's on 1 MB of random bytes and on all-ones bytes", "[crc64]") {
  const auto seed = GENERATE(2u, 3u, 4u);
  CAPTURE(seed);
  const auto random = random_bytes(1 << 20, seed);
  const std::uint64_t expected = library_crc64(random);
  REQUIRE(expected != 0);  // not a vacuous comparison of two zeros
  CHECK(crc64(random) == expected);
  const std::vector<std::byte> ones((1 << 20) + 3, std::byte{0xFF});
  CHECK(crc64(ones) == library_crc64(ones));
}

TEST_CASE("crc64 continued over arbitrary split points equals the library's over the whole", "[crc64]") {
  const auto buffer = random_bytes(10000, 5);
  const std::span<const std::byte> all(buffer);
  const std::uint64_t expected = library_crc64(all);
  std::mt19937_64 rng(6);
  for (int trial = 0; trial < 200; ++trial) {
    // Up to 12 pieces of random sizes, empty pieces included.
    std::uniform_int_distribution<std::size_t> cut(0, all.size());
    std::vector<std::size_t> cuts{0, all.size()};
    const int pieces = 1 + static_cast<int>(rng() % 12);
    for (int i = 1; i < pieces; ++i) cuts.push_back(cut(rng));
    std::sort(cuts.begin(), cuts.end());
    std::uint64_t crc = 0, reference = 0;
    for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
      const auto piece = all.subspan(cuts[i], cuts[i + 1] - cuts[i]);
      crc = crc64_update(crc, piece);
      reference = library_crc64(piece, reference);
    }
    CAPTURE(trial, cuts);
    REQUIRE(crc == expected);
    REQUIRE(reference == expected);
  }
}
