// STATUS <-> Status (status.md), body packed and unpacked by igtl::StatusMessage, and the
// documented mapping of the engine's error kinds to STATUS codes.
//
// Content: uint16 CODE, int64 SUBCODE, char[20] ERROR_NAME (zero padded), then the status
// message, NUL terminated (at least the NUL). Our mapping (error kind -> CODE, meaning):
//   kOk -> 1 OK            kInvalidInput -> 0 invalid packet / bad request content
//   kInternal -> 2 unknown error   kNotFound -> 4 (model, volume, device)
//   kBusy -> 6 (a registration is already running)   kTimeout -> 7 (peer stalled)
//   kTooLarge -> 8 overflow (above a size limit)     kChecksum -> 9 CRC mismatch
//   kConfiguration -> 10   kOutOfResources -> 11 (memory, disk)
//   kUnknownCommand -> 12 illegal/unknown instruction   kNotReady -> 13 (no model loaded)
//   kNotConverged -> 2 unknown error, with SUBCODE 1 and ERROR_NAME "NotConverged"
//   kShuttingDown -> 19
// SUBCODE is 0 unless stated; ERROR_NAME is the kind's name; the message says what failed.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "protocol/frame.h"

namespace brainshift::protocol {

inline constexpr std::size_t kStatusHeaderSize = 30;
inline constexpr std::size_t kStatusErrorNameMaxBytes = 20;

struct Status {
  std::uint16_t code = 1;        // STATUS code, 1 = OK
  std::int64_t subcode = 0;
  std::string error_name;        // at most 20 bytes
  std::string message;           // no NUL inside
};

enum class ErrorKind {
  kOk, kInvalidInput, kInternal, kNotFound, kBusy, kTimeout, kTooLarge, kChecksum,
  kConfiguration, kOutOfResources, kUnknownCommand, kNotReady, kNotConverged, kShuttingDown,
};

// The STATUS for an engine outcome, following the table above.
Status status_for(ErrorKind kind, std::string message);
std::string_view error_kind_name(ErrorKind kind);

WireMessage encode_status(const Status& status, const Envelope& envelope);
Status decode_status(const Frame& frame);

}  // namespace brainshift::protocol
