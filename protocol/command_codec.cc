#include "protocol/command_codec.h"

#include "protocol/byte_order.h"
#include "protocol/error.h"
#include "protocol/string_codec.h"

namespace brainshift::protocol {
namespace {

constexpr std::string_view kLegacyRequestPrefix = "CMD_";
constexpr std::string_view kLegacyReplyPrefix = "ACK_";

}  // namespace

WireMessage encode_command(std::string_view type, const CommandMessage& c, const Envelope& envelope) {
  const std::string what = std::string(type) + " '" + envelope.device_name + "'";
  if (type != "COMMAND" && type != "RTS_COMMAND") {
    throw ProtocolError("command type '" + std::string(type) + "' is not COMMAND or RTS_COMMAND");
  }
  if (c.command_name.size() > kCommandNameBytes) {
    throw ProtocolError(what + ": command name of " + std::to_string(c.command_name.size()) +
                        " bytes, more than 128");
  }
  if (c.text.size() > 0xffffffffu) throw ProtocolError(what + ": command text too long");
  std::vector<std::byte> content;
  content.reserve(kCommandHeaderSize + c.text.size());
  ByteWriter w(content);
  w.u32(c.command_id);
  w.fixed_text(c.command_name, kCommandNameBytes);
  w.u16(c.encoding);
  w.u32(static_cast<std::uint32_t>(c.text.size()));
  w.text(c.text);
  return encode_message(type, envelope, content);
}

CommandMessage decode_command(const Frame& frame) {
  ByteReader r(frame.content(), frame.header.type + " '" + frame.header.device_name + "'");
  CommandMessage c;
  c.command_id = r.u32("COMMAND_ID");
  c.command_name = r.fixed_text(kCommandNameBytes, "COMMAND_NAME");
  c.encoding = r.u16("ENCODING");
  const std::uint32_t length = r.u32("LENGTH");
  if (r.remaining() != length) {
    throw ProtocolError(r.what() + ": LENGTH says " + std::to_string(length) + " bytes but " +
                        std::to_string(r.remaining()) + " follow");
  }
  auto text = r.take(length, "COMMAND");
  c.text.assign(reinterpret_cast<const char*>(text.data()), text.size());
  return c;
}

std::optional<CommandRequest> as_command_request(const Frame& frame) {
  CommandRequest q;
  q.version = frame.header.version;
  q.device_name = frame.header.device_name;
  std::string text;
  if (frame.header.type == "COMMAND") {
    CommandMessage c = decode_command(frame);
    q.form = CommandRequest::Form::kCommand;
    q.command_id = c.command_id;
    text = std::move(c.text);
  } else if (frame.header.type == "STRING" &&
             frame.header.device_name.starts_with(kLegacyRequestPrefix)) {
    q.form = CommandRequest::Form::kLegacyString;
    q.legacy_id = frame.header.device_name.substr(kLegacyRequestPrefix.size());
    text = decode_string(frame).text;
  } else {
    return std::nullopt;
  }
  q.xml = parse_xml_element(text);
  if (q.xml.name != "Command") {
    throw ProtocolError("command from '" + q.device_name + "': root element is <" + q.xml.name +
                        ">, expected <Command>");
  }
  auto name = q.xml.attribute("Name");
  if (!name || name->empty()) {
    throw ProtocolError("command from '" + q.device_name + "' has no Name attribute");
  }
  q.name = *name;
  return q;
}

std::string command_reply_xml(std::string_view name, const CommandReply& reply) {
  XmlElement e;
  e.name = "CommandReply";
  e.attributes.emplace_back("Name", std::string(name));
  e.attributes.emplace_back("Status", reply.success ? "SUCCESS" : "FAIL");
  e.attributes.emplace_back("Message", reply.message);
  for (const auto& a : reply.attributes) e.attributes.push_back(a);
  return write_xml_element(e);
}

WireMessage encode_command_reply(const CommandRequest& request, const CommandReply& reply,
                                 std::uint64_t timestamp) {
  Envelope env;
  env.version = request.version;
  env.timestamp = timestamp;
  const std::string xml = command_reply_xml(request.name, reply);
  if (request.form == CommandRequest::Form::kCommand) {
    env.device_name = request.device_name;
    CommandMessage c;
    c.command_id = request.command_id;
    c.command_name = request.name.substr(0, kCommandNameBytes);
    c.text = xml;
    return encode_command("RTS_COMMAND", c, env);
  }
  env.device_name = std::string(kLegacyReplyPrefix) + request.legacy_id;
  return encode_string(Text{3, xml}, env);
}

}  // namespace brainshift::protocol
