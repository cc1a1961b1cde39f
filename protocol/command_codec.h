// COMMAND / RTS_COMMAND (command.md, protocol v3) and the PLUS command convention, including
// the legacy STRING form.
//
// Content of both types: uint32 COMMAND_ID, char[128] COMMAND_NAME (zero padded), uint16
// ENCODING (MIBenum, 3 = US-ASCII), uint32 LENGTH, then LENGTH bytes of command text.
// PLUS convention: the text is XML, a request <Command Name="StartRegistration" .../> and
// its answer <CommandReply Name="StartRegistration" Status="SUCCESS|FAIL" Message="..."/>.
// A request comes either as COMMAND (answered by RTS_COMMAND with the same id, name and
// device name) or, legacy form, as a STRING whose device name is CMD_<id> (answered by a
// STRING whose device name is ACK_<id>). Answers use the header version of the request.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "protocol/frame.h"
#include "protocol/xml_element.h"

namespace brainshift::protocol {

inline constexpr std::size_t kCommandNameBytes = 128;
inline constexpr std::size_t kCommandHeaderSize = 138;

struct CommandMessage {
  std::uint32_t command_id = 0;
  std::string command_name;  // at most 128 bytes
  std::uint16_t encoding = 3;
  std::string text;
};

// `type` is "COMMAND" or "RTS_COMMAND".
WireMessage encode_command(std::string_view type, const CommandMessage& command, const Envelope& envelope);
CommandMessage decode_command(const Frame& frame);

struct CommandRequest {
  enum class Form { kCommand, kLegacyString };
  Form form = Form::kCommand;
  HeaderVersion version = HeaderVersion::kV1;
  std::string device_name;      // of the request
  std::uint32_t command_id = 0; // kCommand
  std::string legacy_id;        // kLegacyString: the <id> of CMD_<id>
  std::string name;             // the Name attribute (required)
  XmlElement xml;               // the whole <Command .../> element
};

// A COMMAND frame, or a STRING frame named CMD_<id>, as a request; nullopt for any other
// frame. Throws ProtocolError if it is a command but its XML or Name is missing or malformed.
std::optional<CommandRequest> as_command_request(const Frame& frame);

struct CommandReply {
  bool success = true;
  std::string message;
  std::vector<std::pair<std::string, std::string>> attributes;  // extra reply attributes
};

std::string command_reply_xml(std::string_view name, const CommandReply& reply);
// RTS_COMMAND or ACK_<id> STRING, in the request's header version.
WireMessage encode_command_reply(const CommandRequest& request, const CommandReply& reply,
                                 std::uint64_t timestamp);

}  // namespace brainshift::protocol
