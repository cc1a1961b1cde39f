// RecordingReader: reads a session recording record by record (format in recording_format.h).
//
// next() returns records in file order and nullopt at the end. A short, unrecognised or
// CRC-failing record stops the reading; torn_tail() then tells where and why (the usual
// after-crash case is a torn last record), and good_bytes() where intact data ends. A message
// size above `max_message_bytes` or beyond the end of the file is never allocated. A file
// whose 16-byte header is wrong throws ProtocolError. frame_of() parses a record's message
// into a Frame (CRC checked as on the wire).
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <istream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "protocol/frame_reader.h"
#include "protocol/recording_format.h"

namespace brainshift::protocol {

struct RecordedMessage {
  Direction direction = Direction::kReceived;
  std::int64_t arrival_time_ns = 0;  // ns since the Unix epoch
  std::uint64_t file_offset = 0;     // bytes, where the record starts
  std::vector<std::byte> message;    // header + body as on the wire
};

struct TornTail {
  std::uint64_t offset = 0;  // bytes, where the unreadable record starts
  std::string reason;
};

class RecordingReader {
 public:
  explicit RecordingReader(const std::filesystem::path& path,
                           std::uint64_t max_message_bytes = 1ull << 31);
  // Reads from any stream (used by tests and the fuzzer); the stream must outlive the reader.
  explicit RecordingReader(std::istream& in, std::uint64_t max_message_bytes = 1ull << 31);

  std::optional<RecordedMessage> next();
  const std::optional<TornTail>& torn_tail() const { return torn_; }
  std::uint64_t good_bytes() const { return offset_; }

 private:
  void read_file_header();
  std::optional<RecordedMessage> stop(std::string reason);

  std::unique_ptr<std::ifstream> file_;
  std::istream* in_ = nullptr;
  std::uint64_t size_ = 0;
  std::uint64_t offset_ = 0;
  std::uint64_t max_message_bytes_;
  std::optional<TornTail> torn_;
  bool done_ = false;
};

Frame frame_of(const RecordedMessage& record, ReaderLimits limits = {});

}  // namespace brainshift::protocol
