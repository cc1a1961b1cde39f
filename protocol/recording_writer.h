// RecordingWriter: appends messages to a session recording (format in recording_format.h).
//
// open() creates the file with its header, or reopens an existing recording for appending:
// its header is checked and a torn last record (left by a crash) is cut off first, so new
// records always follow the last intact one. append() writes one record and flushes it, so a
// crash loses at most the record being written. Received frames are recorded from their raw
// header and body, sent messages from their WireMessage pieces; nothing is re-encoded.
// Errors (I/O, a file that is not a recording) throw ProtocolError naming the path.
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>

#include "protocol/frame.h"
#include "protocol/recording_format.h"

namespace brainshift::protocol {

class RecordingWriter {
 public:
  explicit RecordingWriter(const std::filesystem::path& path);

  void append(Direction direction, std::int64_t arrival_time_ns, const Frame& frame);
  void append(Direction direction, std::int64_t arrival_time_ns, const WireMessage& message);

  std::uint64_t records_written() const { return records_written_; }
  // Bytes cut off a torn tail when the file was reopened (0 if it was intact or new).
  std::uint64_t torn_bytes_removed() const { return torn_bytes_removed_; }

 private:
  void write_record(Direction direction, std::int64_t arrival_time_ns,
                    std::initializer_list<std::span<const std::byte>> pieces);

  std::filesystem::path path_;
  std::ofstream out_;
  std::uint64_t records_written_ = 0;
  std::uint64_t torn_bytes_removed_ = 0;
};

}  // namespace brainshift::protocol
