#include <catch2/catch.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

#include "expected_bytes.h"
#include "protocol/error.h"
#include "protocol/frame_reader.h"
#include "protocol/recording_reader.h"
#include "protocol/recording_writer.h"
#include "protocol/string_codec.h"

using namespace brainshift::protocol;
namespace fs = std::filesystem;

namespace {

struct TempFile {
  fs::path path;
  explicit TempFile(const std::string& name)
      : path(fs::temp_directory_path() / ("brainshift_protocol_" + std::to_string(::getpid()) + "_" + name)) {
    fs::remove(path);
  }
  ~TempFile() { fs::remove(path); }
};

WireMessage text_message(const std::string& text, HeaderVersion v = HeaderVersion::kV1) {
  return encode_string(Text{3, text}, Envelope{v, "Note", 0, 0, {}});
}

std::vector<RecordedMessage> read_all(const fs::path& p, std::optional<TornTail>* torn = nullptr) {
  RecordingReader reader(p);
  std::vector<RecordedMessage> out;
  while (auto r = reader.next()) out.push_back(std::move(*r));
  if (torn) *torn = reader.torn_tail();
  return out;
}

}  // namespace

TEST_CASE("a recording has the documented byte layout", "[recording]") {
  TempFile f("layout.igtlrec");
  const WireMessage m = text_message("x");
  {
    RecordingWriter w(f.path);
    w.append(Direction::kSent, 0x1122334455667788, m);
  }
  const auto wire = m.flatten();
  test::Expected e;
  e.raw("BSIGTREC").u32(1).u32(0);
  test::Expected rec;
  rec.u32(0x52454344).u8(1).u8(0).u8(0).u8(0).u64(0x1122334455667788).u64(wire.size()).append(wire);
  e.append(rec.b).u64(crc64(rec.b));
  std::ifstream in(f.path, std::ios::binary);
  std::vector<char> got((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  REQUIRE(got.size() == e.b.size());
  CHECK(std::memcmp(got.data(), e.b.data(), got.size()) == 0);
}

TEST_CASE("messages come back as received, with direction and arrival time, across reopen", "[recording]") {
  TempFile f("roundtrip.igtlrec");
  FrameReader r;
  const auto incoming = text_message("from peer", HeaderVersion::kV2).flatten();
  r.feed(incoming);
  const Frame frame = *r.take_frame();
  {
    RecordingWriter w(f.path);
    w.append(Direction::kReceived, 100, frame);
    w.append(Direction::kSent, 200, text_message("answer"));
  }
  {
    RecordingWriter w(f.path);  // appending to the same session
    CHECK(w.torn_bytes_removed() == 0);
    w.append(Direction::kReceived, 300, text_message("later"));
  }
  const auto recs = read_all(f.path);
  REQUIRE(recs.size() == 3);
  CHECK(recs[0].direction == Direction::kReceived);
  CHECK(recs[0].arrival_time_ns == 100);
  CHECK(recs[0].message == incoming);
  CHECK(recs[1].direction == Direction::kSent);
  CHECK(decode_string(frame_of(recs[1])).text == "answer");
  CHECK(recs[2].arrival_time_ns == 300);
  CHECK(decode_string(frame_of(recs[2])).text == "later");
}

TEST_CASE("a torn last record is detected, skipped, and cut before appending", "[recording]") {
  TempFile f("torn.igtlrec");
  {
    RecordingWriter w(f.path);
    w.append(Direction::kReceived, 1, text_message("one"));
    w.append(Direction::kReceived, 2, text_message("two"));
  }
  const auto full = fs::file_size(f.path);
  const std::uint64_t cut = GENERATE(1, 8, 30, 70);
  CAPTURE(cut);
  fs::resize_file(f.path, full - cut);  // a crash in the middle of writing record "two"
  std::optional<TornTail> torn;
  const auto recs = read_all(f.path, &torn);
  REQUIRE(recs.size() == 1);
  CHECK(decode_string(frame_of(recs[0])).text == "one");
  REQUIRE(torn);
  CHECK(torn->offset == kRecordingHeaderSize + kRecordHeaderSize + recs[0].message.size() + kRecordTrailerSize);
  {
    RecordingWriter w(f.path);
    CHECK(w.torn_bytes_removed() == full - cut - torn->offset);
    w.append(Direction::kReceived, 3, text_message("three"));
  }
  std::optional<TornTail> torn_after;
  const auto after = read_all(f.path, &torn_after);
  REQUIRE(after.size() == 2);
  CHECK_FALSE(torn_after);
  CHECK(decode_string(frame_of(after[1])).text == "three");
}

TEST_CASE("a flipped byte inside a record stops reading there", "[recording]") {
  TempFile f("flip.igtlrec");
  {
    RecordingWriter w(f.path);
    w.append(Direction::kReceived, 1, text_message("one"));
  }
  {
    std::fstream io(f.path, std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(static_cast<std::streamoff>(kRecordingHeaderSize + kRecordHeaderSize + 10));
    io.put('Z');
  }
  std::optional<TornTail> torn;
  CHECK(read_all(f.path, &torn).empty());
  REQUIRE(torn);
  CHECK(torn->reason == "record CRC mismatch");
}

TEST_CASE("a file that is not a recording is refused, also for appending", "[recording]") {
  TempFile f("not.igtlrec");
  { std::ofstream(f.path) << "hello, this is not a recording"; }
  CHECK_THROWS_WITH(RecordingReader(f.path), Catch::Contains("BSIGTREC"));
  CHECK_THROWS_WITH(RecordingWriter(f.path), Catch::Contains("BSIGTREC"));
}

TEST_CASE("a huge message size in a record is never allocated", "[recording]") {
  test::Expected e;
  e.raw("BSIGTREC").u32(1).u32(0);
  e.u32(0x52454344).u8(0).u8(0).u8(0).u8(0).u64(0).u64(1ull << 60).u64(0);
  std::istringstream in(std::string(reinterpret_cast<const char*>(e.b.data()), e.b.size()));
  RecordingReader reader(in);
  CHECK_FALSE(reader.next());
  REQUIRE(reader.torn_tail());
  CHECK_THAT(reader.torn_tail()->reason, Catch::Contains("above the limit"));
}
