#include <catch2/catch.hpp>

#include "expected_bytes.h"
#include "protocol/error.h"
#include "protocol/header.h"

using namespace brainshift::protocol;

TEST_CASE("header encodes to the 58-byte layout of header.md", "[header]") {
  Header h{HeaderVersion::kV2, "TRANSFORM", "Probe", 0x0102030405060708ull, 48, 0xAABBCCDDEEFF0011ull};
  test::Expected e;
  e.u16(2).text("TRANSFORM", 12).text("Probe", 20).u64(0x0102030405060708ull).u64(48).u64(0xAABBCCDDEEFF0011ull);
  const RawHeader raw = encode_header(h);
  CHECK(std::vector<std::byte>(raw.begin(), raw.end()) == e.b);
  const Header back = decode_header(raw);
  CHECK(back.version == HeaderVersion::kV2);
  CHECK(back.type == "TRANSFORM");
  CHECK(back.device_name == "Probe");
  CHECK(back.timestamp == h.timestamp);
  CHECK(back.body_size == 48);
  CHECK(back.crc == h.crc);
}

TEST_CASE("a 20-byte device name fills its field without terminator, 21 bytes are refused", "[header]") {
  const std::string twenty(20, 'D');
  Header h{HeaderVersion::kV1, "STRING", twenty, 0, 0, 0};
  const RawHeader raw = encode_header(h);
  CHECK(decode_header(raw).device_name == twenty);
  h.device_name = twenty + "X";
  CHECK_THROWS_WITH(encode_header(h), Catch::Contains("21 bytes"));
}

TEST_CASE("header decoding refuses unknown versions and unprintable names", "[header]") {
  Header h{HeaderVersion::kV1, "STATUS", "Dev", 0, 0, 0};
  RawHeader raw = encode_header(h);
  raw[1] = std::byte{3};
  CHECK_THROWS_WITH(decode_header(raw), Catch::Contains("version 3"));
  raw = encode_header(h);
  raw[15] = std::byte{0x07};  // inside DEVICE_NAME
  CHECK_THROWS_WITH(decode_header(raw), Catch::Contains("device name"));
  raw = encode_header(h);
  for (int i = 2; i < 14; ++i) raw[i] = std::byte{0};
  CHECK_THROWS_WITH(decode_header(raw), Catch::Contains("message type is empty"));
  CHECK_THROWS(check_type_name("THIRTEEN_CHAR"));
}

TEST_CASE("timestamps convert between nanoseconds and 32.32 fixed point", "[header]") {
  // 3.5 s = seconds 3, fraction 0.5 * 2^32 = 0x80000000.
  CHECK(timestamp_from_ns(3'500'000'000) == ((3ull << 32) | 0x80000000ull));
  CHECK(timestamp_to_ns((3ull << 32) | 0x80000000ull) == 3'500'000'000);
  // Round trip within one nanosecond (the fraction has 0.23 ns resolution).
  const std::int64_t ns = 1'700'000'000'123'456'789;
  CHECK(std::llabs(timestamp_to_ns(timestamp_from_ns(ns)) - ns) <= 1);
}
