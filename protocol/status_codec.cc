#include "protocol/status_codec.h"

#include <igtlStatusMessage.h>

#include "protocol/error.h"
#include "protocol/library_body.h"

namespace brainshift::protocol {

std::string_view error_kind_name(ErrorKind kind) {
  switch (kind) {
    case ErrorKind::kOk: return "";
    case ErrorKind::kInvalidInput: return "InvalidInput";
    case ErrorKind::kInternal: return "Internal";
    case ErrorKind::kNotFound: return "NotFound";
    case ErrorKind::kBusy: return "Busy";
    case ErrorKind::kTimeout: return "Timeout";
    case ErrorKind::kTooLarge: return "TooLarge";
    case ErrorKind::kChecksum: return "Checksum";
    case ErrorKind::kConfiguration: return "Configuration";
    case ErrorKind::kOutOfResources: return "OutOfResources";
    case ErrorKind::kUnknownCommand: return "UnknownCommand";
    case ErrorKind::kNotReady: return "NotReady";
    case ErrorKind::kNotConverged: return "NotConverged";
    case ErrorKind::kShuttingDown: return "ShuttingDown";
  }
  return "Internal";
}

Status status_for(ErrorKind kind, std::string message) {
  Status s;
  s.error_name = std::string(error_kind_name(kind));
  s.message = std::move(message);
  switch (kind) {
    case ErrorKind::kOk: s.code = igtl::StatusMessage::STATUS_OK; break;
    case ErrorKind::kInvalidInput: s.code = igtl::StatusMessage::STATUS_INVALID; break;
    case ErrorKind::kInternal: s.code = igtl::StatusMessage::STATUS_UNKNOWN_ERROR; break;
    case ErrorKind::kNotFound: s.code = igtl::StatusMessage::STATUS_NOT_FOUND; break;
    case ErrorKind::kBusy: s.code = igtl::StatusMessage::STATUS_BUSY; break;
    case ErrorKind::kTimeout: s.code = igtl::StatusMessage::STATUS_TIME_OUT; break;
    case ErrorKind::kTooLarge: s.code = igtl::StatusMessage::STATUS_OVERFLOW; break;
    case ErrorKind::kChecksum: s.code = igtl::StatusMessage::STATUS_CHECKSUM_ERROR; break;
    case ErrorKind::kConfiguration: s.code = igtl::StatusMessage::STATUS_CONFIG_ERROR; break;
    case ErrorKind::kOutOfResources: s.code = igtl::StatusMessage::STATUS_RESOURCE_ERROR; break;
    case ErrorKind::kUnknownCommand: s.code = igtl::StatusMessage::STATUS_UNKNOWN_INSTRUCTION; break;
    case ErrorKind::kNotReady: s.code = igtl::StatusMessage::STATUS_NOT_READY; break;
    case ErrorKind::kNotConverged:
      s.code = igtl::StatusMessage::STATUS_UNKNOWN_ERROR;
      s.subcode = 1;
      break;
    case ErrorKind::kShuttingDown: s.code = igtl::StatusMessage::STATUS_SHUT_DOWN; break;
  }
  return s;
}

WireMessage encode_status(const Status& status, const Envelope& envelope) {
  const std::string what = "STATUS '" + envelope.device_name + "'";
  if (status.error_name.size() > kStatusErrorNameMaxBytes) {
    throw ProtocolError(what + ": error name '" + status.error_name + "' has " +
                        std::to_string(status.error_name.size()) + " bytes, more than 20");
  }
  if (status.message.find('\0') != std::string::npos) {
    throw ProtocolError(what + ": message has a NUL byte at position " +
                        std::to_string(status.message.find('\0')));
  }
  igtl::StatusMessage::Pointer msg = igtl::StatusMessage::New();
  msg->SetCode(status.code);
  msg->SetSubCode(status.subcode);
  msg->SetErrorName(status.error_name.c_str());
  msg->SetStatusString(status.message.c_str());
  return encode_message("STATUS", envelope, packed_content(*msg));
}

Status decode_status(const Frame& frame) {
  const std::string what = "STATUS '" + frame.header.device_name + "'";
  const auto content = frame.content();
  if (content.size() < kStatusHeaderSize + 1) {
    throw ProtocolError(what + ": content of " + std::to_string(content.size()) +
                        " bytes, less than the 30-byte header plus the message terminator");
  }
  if (content.back() != std::byte{0}) {
    throw ProtocolError(what + ": status message is not NUL terminated");
  }
  igtl::StatusMessage::Pointer msg = igtl::StatusMessage::New();
  unpack_with_library(*msg, frame);
  Status s;
  s.code = static_cast<std::uint16_t>(msg->GetCode());
  s.subcode = msg->GetSubCode();
  // ERROR_NAME may fill all 20 bytes without a terminator: bound it ourselves.
  const char* name = msg->GetErrorName();
  std::size_t n = 0;
  while (n < kStatusErrorNameMaxBytes && name[n] != '\0') ++n;
  s.error_name.assign(name, n);
  s.message = msg->GetStatusString();
  return s;
}

}  // namespace brainshift::protocol
