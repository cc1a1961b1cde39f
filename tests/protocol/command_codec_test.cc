#include <catch2/catch.hpp>

#include "expected_bytes.h"
#include "protocol/command_codec.h"
#include "protocol/error.h"
#include "protocol/frame_reader.h"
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

TEST_CASE("COMMAND encodes id, 128-byte name, encoding, length, text (command.md)", "[command]") {
  const std::string xml = "<Command Name=\"Start\" />";
  const auto wire = encode_command("COMMAND", CommandMessage{7, "Start", 3, xml},
                                   Envelope{HeaderVersion::kV2, "Nav", 0, 1, {}}).flatten();
  test::Expected body;
  body.u16(12).u16(0).u32(0).u32(1);
  body.u32(7).text("Start", 128).u16(3).u32(static_cast<std::uint32_t>(xml.size())).raw(xml);
  CHECK(wire == test::message(2, "COMMAND", "Nav", 0, body.b));
  const CommandMessage back = decode_command(read_one(wire));
  CHECK(back.command_id == 7);
  CHECK(back.command_name == "Start");
  CHECK(back.text == xml);
}

TEST_CASE("a v3 COMMAND is answered by RTS_COMMAND with the same id, name, device and version", "[command]") {
  const auto version = GENERATE(HeaderVersion::kV1, HeaderVersion::kV2);
  const auto wire = encode_command("COMMAND",
                                   CommandMessage{42, "StartRegistration", 3,
                                                  "<?xml version=\"1.0\"?><Command Name=\"StartRegistration\" Case='colin27'/>"},
                                   Envelope{version, "Slicer", 0, 0, {}}).flatten();
  const auto request = as_command_request(read_one(wire));
  REQUIRE(request);
  CHECK(request->form == CommandRequest::Form::kCommand);
  CHECK(request->name == "StartRegistration");
  CHECK(request->xml.attribute("Case") == "colin27");
  const auto reply = encode_command_reply(*request, CommandReply{false, "no model \"x\" loaded", {}}, 9).flatten();
  const Frame f = read_one(reply);
  CHECK(f.header.type == "RTS_COMMAND");
  CHECK(f.header.device_name == "Slicer");
  CHECK(f.header.version == version);
  CHECK(f.header.timestamp == 9);
  const CommandMessage c = decode_command(f);
  CHECK(c.command_id == 42);
  CHECK(c.command_name == "StartRegistration");
  CHECK(c.text == "<CommandReply Name=\"StartRegistration\" Status=\"FAIL\" Message=\"no model &quot;x&quot; loaded\" />");
  const XmlElement e = parse_xml_element(c.text);
  CHECK(e.attribute("Message") == "no model \"x\" loaded");
}

TEST_CASE("a legacy CMD_<id> STRING is answered by an ACK_<id> STRING", "[command]") {
  const auto wire = encode_string(Text{3, "<Command Name=\"GetStatus\"></Command>"},
                                  Envelope{HeaderVersion::kV1, "CMD_0017", 0, 0, {}}).flatten();
  const auto request = as_command_request(read_one(wire));
  REQUIRE(request);
  CHECK(request->form == CommandRequest::Form::kLegacyString);
  CHECK(request->legacy_id == "0017");
  CHECK(request->name == "GetStatus");
  const Frame f = read_one(encode_command_reply(*request, CommandReply{true, "idle", {{"Progress", "0"}}}, 0).flatten());
  CHECK(f.header.type == "STRING");
  CHECK(f.header.device_name == "ACK_0017");
  CHECK(f.header.version == HeaderVersion::kV1);
  CHECK(decode_string(f).text == "<CommandReply Name=\"GetStatus\" Status=\"SUCCESS\" Message=\"idle\" Progress=\"0\" />");
}

TEST_CASE("other frames are not commands, malformed commands are errors", "[command]") {
  CHECK_FALSE(as_command_request(read_one(encode_string(Text{3, "hi"}, Envelope{HeaderVersion::kV1, "Note", 0, 0, {}}).flatten())));
  auto cmd = [](const std::string& text) {
    return read_one(encode_string(Text{3, text}, Envelope{HeaderVersion::kV1, "CMD_1", 0, 0, {}}).flatten());
  };
  CHECK_THROWS_WITH(as_command_request(cmd("<Command/>")), Catch::Contains("no Name attribute"));
  CHECK_THROWS_WITH(as_command_request(cmd("<Reply Name=\"x\"/>")), Catch::Contains("<Reply>"));
  CHECK_THROWS_WITH(as_command_request(cmd("<Command Name=\"x\"")), Catch::Contains("XML"));
  CHECK_THROWS_WITH(as_command_request(cmd("<Command Name=\"&bogus;\"/>")), Catch::Contains("&bogus;"));
}

TEST_CASE("COMMAND with a lying length is refused", "[command]") {
  test::Expected body;
  body.u32(1).text("X", 128).u16(3).u32(100).raw("short");
  CHECK_THROWS_WITH(decode_command(read_one(test::message(1, "COMMAND", "D", 0, body.b))),
                    Catch::Contains("LENGTH says 100 bytes but 5 follow"));
}
