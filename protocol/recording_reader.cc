#include "protocol/recording_reader.h"

#include <cstring>

#include "protocol/byte_order.h"
#include "protocol/crc64.h"
#include "protocol/error.h"

namespace brainshift::protocol {

RecordingReader::RecordingReader(const std::filesystem::path& path, std::uint64_t max_message_bytes)
    : file_(std::make_unique<std::ifstream>(path, std::ios::binary)), in_(file_.get()),
      max_message_bytes_(max_message_bytes) {
  if (!*file_) throw ProtocolError("cannot open recording " + path.string());
  read_file_header();
}

RecordingReader::RecordingReader(std::istream& in, std::uint64_t max_message_bytes)
    : in_(&in), max_message_bytes_(max_message_bytes) {
  read_file_header();
}

void RecordingReader::read_file_header() {
  in_->seekg(0, std::ios::end);
  const auto end = in_->tellg();
  in_->seekg(0, std::ios::beg);
  size_ = end < 0 ? 0 : static_cast<std::uint64_t>(end);
  std::byte header[kRecordingHeaderSize];
  if (size_ < kRecordingHeaderSize || !in_->read(reinterpret_cast<char*>(header), kRecordingHeaderSize)) {
    throw ProtocolError("recording of " + std::to_string(size_) + " bytes is shorter than its 16-byte header");
  }
  if (std::memcmp(header, kRecordingMagic, sizeof kRecordingMagic) != 0) {
    throw ProtocolError("not a recording: the file does not start with BSIGTREC");
  }
  ByteReader r(std::span<const std::byte>(header).subspan(8), "recording header");
  const std::uint32_t version = r.u32("format version");
  if (version != kRecordingFormatVersion) {
    throw ProtocolError("recording format version " + std::to_string(version) + " is not 1");
  }
  offset_ = kRecordingHeaderSize;
}

std::optional<RecordedMessage> RecordingReader::stop(std::string reason) {
  torn_ = TornTail{offset_, std::move(reason)};
  done_ = true;
  return std::nullopt;
}

std::optional<RecordedMessage> RecordingReader::next() {
  if (done_) return std::nullopt;
  const std::uint64_t left = size_ - offset_;
  if (left == 0) {
    done_ = true;
    return std::nullopt;
  }
  if (left < kRecordHeaderSize + kRecordTrailerSize) {
    return stop("record header torn: " + std::to_string(left) + " bytes left");
  }
  std::byte head[kRecordHeaderSize];
  in_->seekg(static_cast<std::streamoff>(offset_));
  if (!in_->read(reinterpret_cast<char*>(head), kRecordHeaderSize)) return stop("read failed");
  ByteReader r(head, "record");
  RecordedMessage rec;
  rec.file_offset = offset_;
  const std::uint32_t magic = r.u32("magic");
  if (magic != kRecordMagic) return stop("bad record magic " + std::to_string(magic));
  const std::uint8_t direction = r.u8("direction");
  if (direction > 1) return stop("bad direction " + std::to_string(direction));
  rec.direction = static_cast<Direction>(direction);
  r.take(3, "reserved");
  rec.arrival_time_ns = r.i64("arrival_time_ns");
  const std::uint64_t size = r.u64("message_size");
  if (size > max_message_bytes_) {
    return stop("message of " + std::to_string(size) + " bytes above the limit of " +
                std::to_string(max_message_bytes_));
  }
  if (size > left - kRecordHeaderSize - kRecordTrailerSize) {
    return stop("record torn: message of " + std::to_string(size) + " bytes, only " +
                std::to_string(left - kRecordHeaderSize - kRecordTrailerSize) + " left");
  }
  rec.message.resize(static_cast<std::size_t>(size));
  std::byte trailer[kRecordTrailerSize];
  if (!in_->read(reinterpret_cast<char*>(rec.message.data()), static_cast<std::streamsize>(size)) ||
      !in_->read(reinterpret_cast<char*>(trailer), kRecordTrailerSize)) {
    return stop("read failed");
  }
  const std::uint64_t crc = crc64_update(crc64(head), rec.message);
  ByteReader t(trailer, "record trailer");
  const std::uint64_t stored = t.u64("record_crc");
  if (crc != stored) return stop("record CRC mismatch");
  offset_ += kRecordHeaderSize + size + kRecordTrailerSize;
  return rec;
}

Frame frame_of(const RecordedMessage& record, ReaderLimits limits) {
  FrameReader reader(limits);
  const std::size_t used = reader.feed(record.message);
  auto frame = reader.take_frame();
  if (!frame || used != record.message.size()) {
    throw ProtocolError("recorded message at offset " + std::to_string(record.file_offset) + " of " +
                        std::to_string(record.message.size()) + " bytes is not exactly one message");
  }
  return std::move(*frame);
}

}  // namespace brainshift::protocol
