#include "protocol/recording_writer.h"

#include <cstring>
#include <system_error>

#include "protocol/byte_order.h"
#include "protocol/crc64.h"
#include "protocol/error.h"
#include "protocol/recording_reader.h"

namespace brainshift::protocol {

RecordingWriter::RecordingWriter(const std::filesystem::path& path) : path_(path) {
  std::error_code ec;
  const bool exists = std::filesystem::exists(path, ec);
  const std::uint64_t size = exists ? std::filesystem::file_size(path, ec) : 0;
  if (exists && size > 0) {
    std::uint64_t good = 0;
    {
      RecordingReader reader(path);  // throws if the header is not a recording's
      while (reader.next()) {
      }
      good = reader.good_bytes();
    }
    if (good < size) {
      std::filesystem::resize_file(path, good, ec);
      if (ec) throw ProtocolError("cannot cut the torn tail of " + path.string() + ": " + ec.message());
      torn_bytes_removed_ = size - good;
    }
    out_.open(path, std::ios::binary | std::ios::app);
  } else {
    out_.open(path, std::ios::binary | std::ios::trunc);
    std::vector<std::byte> header;
    ByteWriter w(header);
    w.bytes(std::as_bytes(std::span<const char>(kRecordingMagic)));
    w.u32(kRecordingFormatVersion);
    w.u32(0);
    out_.write(reinterpret_cast<const char*>(header.data()), static_cast<std::streamsize>(header.size()));
    out_.flush();
  }
  if (!out_) throw ProtocolError("cannot open recording " + path.string() + " for appending");
}

void RecordingWriter::write_record(Direction direction, std::int64_t arrival_time_ns,
                                   std::initializer_list<std::span<const std::byte>> pieces) {
  std::uint64_t message_size = 0;
  for (auto p : pieces) message_size += p.size();
  std::vector<std::byte> head;
  ByteWriter w(head);
  w.u32(kRecordMagic);
  w.u8(static_cast<std::uint8_t>(direction));
  w.u8(0);
  w.u8(0);
  w.u8(0);
  w.i64(arrival_time_ns);
  w.u64(message_size);
  std::uint64_t crc = crc64(head);
  for (auto p : pieces) crc = crc64_update(crc, p);
  std::vector<std::byte> trailer;
  ByteWriter t(trailer);
  t.u64(crc);
  out_.write(reinterpret_cast<const char*>(head.data()), static_cast<std::streamsize>(head.size()));
  for (auto p : pieces) out_.write(reinterpret_cast<const char*>(p.data()), static_cast<std::streamsize>(p.size()));
  out_.write(reinterpret_cast<const char*>(trailer.data()), static_cast<std::streamsize>(trailer.size()));
  out_.flush();
  if (!out_) throw ProtocolError("writing record " + std::to_string(records_written_) + " to " + path_.string() + " failed");
  ++records_written_;
}

void RecordingWriter::append(Direction direction, std::int64_t arrival_time_ns, const Frame& frame) {
  write_record(direction, arrival_time_ns, {frame.raw_header, frame.body});
}

void RecordingWriter::append(Direction direction, std::int64_t arrival_time_ns, const WireMessage& message) {
  write_record(direction, arrival_time_ns, {message.head, message.bulk, message.tail});
}

}  // namespace brainshift::protocol
