#include "protocol/frame_reader.h"

#include <algorithm>
#include <cstring>

#include "protocol/crc64.h"
#include "protocol/error.h"

namespace brainshift::protocol {

std::uint64_t ReaderLimits::limit_for(std::string_view type) const {
  if (type == "IMAGE" || type == "POLYDATA" || type == "NDARRAY") return max_bulk_body_bytes;
  return max_control_body_bytes;
}

void FrameReader::fail(const std::string& why) {
  state_ = State::kFailed;
  failure_ = why;
  throw ProtocolError(why);
}

std::span<std::byte> FrameReader::writable() {
  switch (state_) {
    case State::kHeader:
      return std::span<std::byte>(header_buf_).subspan(header_filled_);
    case State::kBody:
      return std::span<std::byte>(current_.body).subspan(body_filled_);
    case State::kFailed:
      break;
  }
  throw ProtocolError("reader failed earlier: " + failure_);
}

void FrameReader::commit(std::size_t n) {
  const std::size_t room = writable().size();
  if (n > room) {
    fail("commit of " + std::to_string(n) + " bytes exceeds the " + std::to_string(room) +
         " writable bytes");
  }
  if (state_ == State::kHeader) {
    header_filled_ += n;
    if (header_filled_ == kHeaderSize) on_header_complete();
  } else {
    body_filled_ += n;
    if (body_filled_ == current_.body.size()) on_body_complete();
  }
}

std::size_t FrameReader::feed(std::span<const std::byte> data) {
  std::size_t consumed = 0;
  while (consumed < data.size()) {
    auto dst = writable();
    const std::size_t n = std::min(dst.size(), data.size() - consumed);
    std::memcpy(dst.data(), data.data() + consumed, n);
    consumed += n;
    const bool frames_before = has_frame();
    commit(n);
    if (!frames_before && has_frame()) break;
  }
  return consumed;
}

void FrameReader::on_header_complete() {
  Header h;
  try {
    h = decode_header(header_buf_);
  } catch (const ProtocolError& e) {
    fail(e.what());
  }
  const std::uint64_t limit = limits_.limit_for(h.type);
  if (h.body_size > limit) {
    fail(h.type + " message '" + h.device_name + "' announces a body of " +
         std::to_string(h.body_size) + " bytes, more than the limit of " +
         std::to_string(limit) + " bytes");
  }
  current_ = Frame{};
  current_.raw_header = header_buf_;
  current_.header = std::move(h);
  current_.body.resize(static_cast<std::size_t>(current_.header.body_size));
  body_filled_ = 0;
  header_filled_ = 0;
  state_ = State::kBody;
  if (current_.body.empty()) on_body_complete();
}

void FrameReader::on_body_complete() {
  if (limits_.verify_crc) {
    const std::uint64_t crc = crc64(current_.body);
    if (crc != current_.header.crc) {
      fail(current_.header.type + " message '" + current_.header.device_name +
           "': CRC64 of the " + std::to_string(current_.body.size()) + "-byte body is " +
           std::to_string(crc) + " but the header says " + std::to_string(current_.header.crc));
    }
  }
  try {
    parse_body_layout(current_);
  } catch (const ProtocolError& e) {
    fail(e.what());
  }
  ready_.push_back(std::move(current_));
  current_ = Frame{};
  body_filled_ = 0;
  state_ = State::kHeader;
}

std::optional<Frame> FrameReader::take_frame() {
  if (ready_.empty()) return std::nullopt;
  Frame f = std::move(ready_.front());
  ready_.pop_front();
  return f;
}

std::uint64_t FrameReader::bytes_pending() const {
  switch (state_) {
    case State::kHeader: return kHeaderSize - header_filled_;
    case State::kBody: return current_.body.size() - body_filled_;
    case State::kFailed: break;
  }
  return 0;
}

}  // namespace brainshift::protocol
