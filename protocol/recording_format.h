// The session-recording file format (.igtlrec): every message of a session, as on the wire.
//
//   file header, 16 bytes: char[8] "BSIGTREC", uint32 format version (1), uint32 reserved (0)
//   then records, back to back:
//     uint32 magic "RECD" (0x52454344)
//     uint8  direction: 0 = received from the peer, 1 = sent to the peer
//     uint8  reserved[3] = 0
//     int64  arrival_time_ns   nanoseconds since the Unix epoch, the recorder's clock
//     uint64 message_size      bytes of the wire message that follows
//     byte   message[message_size]   header (58, v1 or v2) + body, exactly as on the wire
//     uint64 record_crc        CRC64 (crc64.h) of the record from magic to the message's end
// Numbers big-endian. Records are only appended and flushed one by one, so after a crash only
// the last record can be torn: a reader stops at the first record that is short, has a bad
// magic or a bad record_crc, and reports it (torn tail) instead of failing.
#pragma once

#include <cstddef>
#include <cstdint>

namespace brainshift::protocol {

inline constexpr char kRecordingMagic[8] = {'B', 'S', 'I', 'G', 'T', 'R', 'E', 'C'};
inline constexpr std::uint32_t kRecordingFormatVersion = 1;
inline constexpr std::size_t kRecordingHeaderSize = 16;
inline constexpr std::uint32_t kRecordMagic = 0x52454344;  // "RECD"
inline constexpr std::size_t kRecordHeaderSize = 24;       // magic .. message_size
inline constexpr std::size_t kRecordTrailerSize = 8;       // record_crc

enum class Direction : std::uint8_t { kReceived = 0, kSent = 1 };

}  // namespace brainshift::protocol
