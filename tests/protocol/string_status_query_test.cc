#include <catch2/catch.hpp>

#include "expected_bytes.h"
#include "protocol/error.h"
#include "protocol/frame_reader.h"
#include "protocol/message.h"
#include "protocol/query_codec.h"
#include "protocol/status_codec.h"
#include "protocol/string_codec.h"

using namespace brainshift::protocol;

namespace {

Frame read_one(const std::vector<std::byte>& wire) {
  FrameReader r;
  REQUIRE(r.feed(wire) == wire.size());
  auto f = r.take_frame();
  REQUIRE(f);
  return std::move(*f);
}

}  // namespace

TEST_CASE("STRING encodes as encoding, length, text (string.md)", "[string]") {
  const auto wire = encode_string(Text{3, "hello"}, Envelope{HeaderVersion::kV1, "Msg", 0, 0, {}}).flatten();
  test::Expected body;
  body.u16(3).u16(5).raw("hello");
  CHECK(wire == test::message(1, "STRING", "Msg", 0, body.b));
  const Text back = decode_string(read_one(wire));
  CHECK(back.text == "hello");
  CHECK(back.encoding == 3);
}

TEST_CASE("STRING with a lying length is refused", "[string]") {
  test::Expected body;
  body.u16(3).u16(50).raw("hello");
  CHECK_THROWS_WITH(decode_string(read_one(test::message(1, "STRING", "M", 0, body.b))),
                    Catch::Contains("LENGTH says 50 bytes but 5 follow"));
}

TEST_CASE("STATUS encodes code, subcode, error name, NUL-terminated message (status.md)", "[status]") {
  const Status s{6, -2, "Busy", "registration running"};
  const auto wire = encode_status(s, Envelope{HeaderVersion::kV2, "Srv", 0, 1, {}}).flatten();
  test::Expected body;
  body.u16(12).u16(0).u32(0).u32(1);
  body.u16(6).u64(static_cast<std::uint64_t>(-2)).text("Busy", 20).raw("registration running").u8(0);
  CHECK(wire == test::message(2, "STATUS", "Srv", 0, body.b));
  const Status back = decode_status(read_one(wire));
  CHECK(back.code == 6);
  CHECK(back.subcode == -2);
  CHECK(back.error_name == "Busy");
  CHECK(back.message == "registration running");
}

TEST_CASE("STATUS without its terminator or header is refused", "[status]") {
  test::Expected body;
  body.u16(1).u64(0).text("", 20).raw("no terminator");
  CHECK_THROWS_WITH(decode_status(read_one(test::message(1, "STATUS", "S", 0, body.b))),
                    Catch::Contains("not NUL terminated"));
  test::Expected tiny;
  tiny.u16(1);
  CHECK_THROWS_WITH(decode_status(read_one(test::message(1, "STATUS", "S", 0, tiny.b))),
                    Catch::Contains("2 bytes"));
}

TEST_CASE("engine error kinds map to the documented STATUS codes", "[status]") {
  CHECK(status_for(ErrorKind::kOk, "").code == 1);
  CHECK(status_for(ErrorKind::kInvalidInput, "").code == 0);
  CHECK(status_for(ErrorKind::kNotFound, "").code == 4);
  CHECK(status_for(ErrorKind::kBusy, "").code == 6);
  CHECK(status_for(ErrorKind::kTimeout, "").code == 7);
  CHECK(status_for(ErrorKind::kTooLarge, "").code == 8);
  CHECK(status_for(ErrorKind::kChecksum, "").code == 9);
  CHECK(status_for(ErrorKind::kConfiguration, "").code == 10);
  CHECK(status_for(ErrorKind::kOutOfResources, "").code == 11);
  CHECK(status_for(ErrorKind::kUnknownCommand, "").code == 12);
  CHECK(status_for(ErrorKind::kNotReady, "").code == 13);
  CHECK(status_for(ErrorKind::kShuttingDown, "").code == 19);
  const Status nc = status_for(ErrorKind::kNotConverged, "PGS stopped at 500 sweeps");
  CHECK(nc.code == 2);
  CHECK(nc.subcode == 1);
  CHECK(nc.error_name == "NotConverged");
  CHECK(nc.message == "PGS stopped at 500 sweeps");
}

TEST_CASE("GET_STATUS and GET_CAPABIL have empty content, CAPABILITY lists 12-byte names", "[query]") {
  const auto q = encode_query("GET_CAPABIL", Envelope{HeaderVersion::kV1, "", 0, 0, {}}).flatten();
  CHECK(q == test::message(1, "GET_CAPABIL", "", 0, {}));
  const Frame fq = read_one(q);
  CHECK_NOTHROW(decode_query(fq, "GET_CAPABIL"));
  CHECK(std::holds_alternative<Query>(decode_message(fq)));

  const auto cap = encode_capability({"IMAGE", "TRANSFORM"}, Envelope{HeaderVersion::kV1, "Srv", 0, 0, {}}).flatten();
  test::Expected body;
  body.text("IMAGE", 12).text("TRANSFORM", 12);
  CHECK(cap == test::message(1, "CAPABILITY", "Srv", 0, body.b));
  CHECK(decode_capability(read_one(cap)) == std::vector<std::string>{"IMAGE", "TRANSFORM"});

  test::Expected odd;
  odd.text("IMAGE", 13);
  CHECK_THROWS_WITH(decode_capability(read_one(test::message(1, "CAPABILITY", "S", 0, odd.b))),
                    Catch::Contains("not a multiple of 12"));
  test::Expected with_body;
  with_body.u8(1);
  CHECK_THROWS_WITH(decode_query(read_one(test::message(1, "GET_STATUS", "", 0, with_body.b)), "GET_STATUS"),
                    Catch::Contains("expected none"));
}
