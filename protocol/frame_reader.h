// FrameReader: incremental, bounded parsing of a byte stream into Frames (pure state machine).
//
// Feed it bytes as they arrive, in pieces of any size; it yields complete Frames. The body
// size announced by a header is checked against ReaderLimits before anything is allocated,
// and the body buffer is allocated once at its exact size. To read large bodies without
// copies, a socket can receive straight into writable() and then commit(n). The CRC64 is
// checked over the whole body (v2: extended header and metadata included). Any violation
// throws ProtocolError naming the value; the reader is then failed (framing is lost, the
// connection must be closed) and throws again on further input. No I/O, no clocks: timeouts
// belong to the caller (frame_io.h).
#pragma once

#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "protocol/frame.h"

namespace brainshift::protocol {

struct ReaderLimits {
  // Bulk types (IMAGE, POLYDATA, NDARRAY): a 256^3 3-component float field is 201 MB.
  std::uint64_t max_bulk_body_bytes = 1ull << 30;  // bytes
  // Every other type (TRANSFORM, STRING, STATUS, COMMAND, ...).
  std::uint64_t max_control_body_bytes = 1ull << 20;  // bytes
  bool verify_crc = true;  // false only for fuzzing decoders behind the checksum

  std::uint64_t limit_for(std::string_view type) const;
};

class FrameReader {
 public:
  explicit FrameReader(ReaderLimits limits = {}) : limits_(limits) {}

  // Copies as much of `data` as the current frame needs; returns the bytes consumed
  // (all of them unless a frame completed first). Call again with the rest.
  std::size_t feed(std::span<const std::byte> data);

  // Where the next incoming bytes go (inside the header or the body buffer), never empty
  // while not failed; after writing n <= writable().size() bytes there, call commit(n).
  std::span<std::byte> writable();
  void commit(std::size_t n);

  std::optional<Frame> take_frame();
  bool has_frame() const { return !ready_.empty(); }
  // True between messages (no partial header or body pending): a clean place to stop.
  bool at_boundary() const { return state_ == State::kHeader && header_filled_ == 0; }
  std::uint64_t bytes_pending() const;  // bytes still needed to finish the current frame

 private:
  enum class State { kHeader, kBody, kFailed };
  void on_header_complete();
  void on_body_complete();
  [[noreturn]] void fail(const std::string& why);

  ReaderLimits limits_;
  State state_ = State::kHeader;
  std::string failure_;
  RawHeader header_buf_{};
  std::size_t header_filled_ = 0;
  Frame current_;
  std::size_t body_filled_ = 0;
  std::deque<Frame> ready_;
};

}  // namespace brainshift::protocol
