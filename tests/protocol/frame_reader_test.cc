#include <catch2/catch.hpp>

#include "expected_bytes.h"
#include "protocol/error.h"
#include "protocol/frame_reader.h"

using namespace brainshift::protocol;

namespace {

// The bytes of a string literal, embedded NULs included, terminator excluded.
template <std::size_t N>
std::vector<std::byte> bytes_of(const char (&s)[N]) {
  const auto b = std::as_bytes(std::span<const char>(s, N - 1));
  return {b.begin(), b.end()};
}

}  // namespace

TEST_CASE("v1 frame: content equals the body, read back one byte at a time", "[frame]") {
  const auto content = bytes_of("hello");
  const auto wire = encode_message("NDARRAY", Envelope{HeaderVersion::kV1, "Dev", 42, 0, {}}, content).flatten();
  CHECK(wire == test::message(1, "NDARRAY", "Dev", 42, content));
  FrameReader r;
  for (std::size_t i = 0; i + 1 < wire.size(); ++i) {
    REQUIRE(r.feed(std::span(wire).subspan(i, 1)) == 1);
    REQUIRE_FALSE(r.has_frame());
  }
  r.feed(std::span(wire).subspan(wire.size() - 1));
  auto f = r.take_frame();
  REQUIRE(f);
  CHECK(f->header.type == "NDARRAY");
  CHECK(f->header.timestamp == 42);
  CHECK(std::vector<std::byte>(f->content().begin(), f->content().end()) == content);
  CHECK(r.at_boundary());
}

TEST_CASE("v2 frame: extended header, content and metadata in the reference layout", "[frame]") {
  const auto content = bytes_of("abc");
  Envelope env{HeaderVersion::kV2, "Dev", 0, 0x01020304, {{"Unit", 3, "mm"}, {"K", 106, "vv"}}};
  const auto wire = encode_message("STRING", env, content).flatten();
  // Extended header: size 12, metadata header 2 + 8 * 2 = 18, metadata 4+2 + 1+2 = 9, id.
  test::Expected body;
  body.u16(12).u16(18).u32(9).u32(0x01020304).raw("abc");
  body.u16(2).u16(4).u16(3).u32(2).u16(1).u16(106).u32(2).raw("Unitmm").raw("Kvv");
  CHECK(wire == test::message(2, "STRING", "Dev", 0, body.b));

  FrameReader r;
  CHECK(r.feed(wire) == wire.size());
  auto f = r.take_frame();
  REQUIRE(f);
  CHECK(f->header.version == HeaderVersion::kV2);
  CHECK(f->message_id == 0x01020304u);
  CHECK(std::vector<std::byte>(f->content().begin(), f->content().end()) == content);
  REQUIRE(f->metadata.size() == 2);
  CHECK(f->metadata[0] == MetadataEntry{"Unit", 3, "mm"});
  CHECK(f->metadata[1] == MetadataEntry{"K", 106, "vv"});
  CHECK(answer_version(*f) == HeaderVersion::kV2);
}

TEST_CASE("v2 without metadata has a zero metadata header", "[frame]") {
  const auto wire = encode_message("GET_STATUS", Envelope{HeaderVersion::kV2, "", 0, 9, {}}, {}).flatten();
  test::Expected body;
  body.u16(12).u16(0).u32(0).u32(9);
  CHECK(wire == test::message(2, "GET_STATUS", "", 0, body.b));
}

TEST_CASE("v1 cannot carry metadata", "[frame]") {
  CHECK_THROWS_WITH(encode_message("STRING", Envelope{HeaderVersion::kV1, "D", 0, 0, {{"a", 3, "b"}}}, {}),
                    Catch::Contains("v1 cannot carry metadata"));
}

TEST_CASE("a CRC mismatch is rejected and the reader stays failed", "[frame]") {
  auto wire = encode_message("STRING", Envelope{}, bytes_of("\0\3\0\1x")).flatten();
  wire.back() ^= std::byte{1};
  FrameReader r;
  CHECK_THROWS_WITH(r.feed(wire), Catch::Contains("CRC64"));
  CHECK_THROWS_WITH(r.feed(wire), Catch::Contains("failed earlier"));
}

TEST_CASE("a CRC over the extended header and metadata too (v2)", "[frame]") {
  Envelope env{HeaderVersion::kV2, "D", 0, 5, {{"k", 3, "v"}}};
  auto wire = encode_message("STRING", env, bytes_of("\0\3\0\1x")).flatten();
  SECTION("flip a bit of the message id") { wire[kHeaderSize + 11] ^= std::byte{1}; }
  SECTION("flip a bit of a metadata value") { wire.back() ^= std::byte{1}; }
  FrameReader r;
  CHECK_THROWS_WITH(r.feed(wire), Catch::Contains("CRC64"));
}

TEST_CASE("body size is checked against the limit right after the header", "[frame]") {
  ReaderLimits limits;
  limits.max_control_body_bytes = 100;
  limits.max_bulk_body_bytes = 1000;
  Header h{HeaderVersion::kV1, "STRING", "Big", 0, 101, 0};
  const RawHeader raw = encode_header(h);
  FrameReader r(limits);
  // Only the header is fed: the error comes before any body byte is read or allocated.
  CHECK_THROWS_WITH(r.feed(raw), Catch::Contains("101 bytes, more than the limit of 100"));

  h.type = "IMAGE";
  h.body_size = 1ull << 62;
  FrameReader r2(limits);
  CHECK_THROWS_WITH(r2.feed(encode_header(h)), Catch::Contains("limit of 1000"));
  h.body_size = 1000;
  FrameReader r3(limits);
  CHECK_NOTHROW(r3.feed(encode_header(h)));
  CHECK(r3.bytes_pending() == 1000);
}

TEST_CASE("truncated input yields no frame and says how much is missing", "[frame]") {
  const auto wire = encode_message("STRING", Envelope{}, bytes_of("\0\3\0\2xy")).flatten();
  FrameReader r;
  r.feed(std::span(wire).first(wire.size() - 3));
  CHECK_FALSE(r.has_frame());
  CHECK_FALSE(r.at_boundary());
  CHECK(r.bytes_pending() == 3);
}

TEST_CASE("two messages in one buffer come out one at a time", "[frame]") {
  auto a = encode_message("STRING", Envelope{HeaderVersion::kV1, "A", 0, 0, {}}, bytes_of("1")).flatten();
  const auto b = encode_message("STRING", Envelope{HeaderVersion::kV2, "B", 0, 0, {}}, bytes_of("2")).flatten();
  a.insert(a.end(), b.begin(), b.end());
  FrameReader r;
  const std::size_t first = r.feed(a);
  CHECK(first == a.size() - b.size());
  r.feed(std::span(a).subspan(first));
  CHECK(r.take_frame()->header.device_name == "A");
  auto second = r.take_frame();
  REQUIRE(second);
  CHECK(second->header.device_name == "B");
  CHECK(answer_version(*second) == HeaderVersion::kV2);
}

TEST_CASE("inconsistent v2 sizes are rejected with the numbers", "[frame]") {
  test::Expected body;
  SECTION("metadata larger than the body") { body.u16(12).u16(10).u32(1000).u32(0); }
  SECTION("extended header too small") { body.u16(8).u16(0).u32(0).u32(0); }
  SECTION("entry count disagrees with the metadata header size") {
    body.u16(12).u16(18).u32(0).u32(0).u16(1).u16(0).u16(3).u32(0).u16(0).u16(3).u32(0);
  }
  SECTION("body shorter than an extended header") { body.u16(12); }
  const auto wire = test::message(2, "STRING", "D", 0, body.b);
  FrameReader r;
  CHECK_THROWS_AS(r.feed(wire), ProtocolError);
}
