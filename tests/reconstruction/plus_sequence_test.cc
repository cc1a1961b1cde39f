#include "reconstruction/plus_sequence.h"

#include <catch2/catch.hpp>
#include <unistd.h>
#include <zlib.h>

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <sstream>
#include <stdexcept>

using namespace brainshift;
using Catch::Matchers::Contains;

namespace {

namespace fs = std::filesystem;

// The test sequence: 3 frames of 4 x 3 pixels, pixel (c, r) of frame f = 100 f + 10 r + c.
constexpr int kColumns = 4;
constexpr int kRows = 3;
constexpr int kFrames = 3;

std::uint8_t pixel(int f, int r, int c) { return static_cast<std::uint8_t>(100 * f + 10 * r + c); }

std::vector<std::uint8_t> test_pixels() {
  std::vector<std::uint8_t> pixels;
  for (int f = 0; f < kFrames; ++f) {
    for (int r = 0; r < kRows; ++r) {
      for (int c = 0; c < kColumns; ++c) pixels.push_back(pixel(f, r, c));
    }
  }
  return pixels;
}

// ImageToReference: 0.2 mm pixels moved 10 mm along x per frame; ProbeToReference: 5 mm
// along y per frame.
Matrix4Rows image_to_reference(int f) { return {0.2, 0, 0, 10.0 * f, 0, 0.2, 0, 0, 0, 0, 1, -3, 0, 0, 0, 1}; }
Matrix4Rows probe_to_reference(int f) { return {0, -1, 0, 0, 1, 0, 0, 5.0 * f, 0, 0, 1, 0, 0, 0, 0, 1}; }

std::string numbers(const Matrix4Rows& matrix) {
  std::ostringstream text;
  text << std::setprecision(17);
  for (double value : matrix) text << value << ' ';
  return text.str();
}

// Header lines, name and value, in file order.
struct Line {
  std::string name;
  std::string value;
};
using Lines = std::vector<Line>;

// Replaces the value of `name`, or adds the line (before ElementDataFile, which ends a MetaImage header).
void set(Lines& lines, const std::string& name, const std::string& value) {
  for (Line& line : lines) {
    if (line.name == name) {
      line.value = value;
      return;
    }
  }
  auto end = lines.end();
  if (!lines.empty() && lines.back().name == "ElementDataFile") --end;
  lines.insert(end, {name, value});
}

void erase(Lines& lines, const std::string& name) {
  std::erase_if(lines, [&](const Line& line) { return line.name == name; });
}

std::string frame_key(int f, const std::string& name) {
  std::ostringstream key;
  key << "Seq_Frame" << std::setw(4) << std::setfill('0') << f << '_' << name;
  return key.str();
}

// Per frame: both transforms (ProbeToReference INVALID in frame 1; frame 2 without an
// ImageToReference status, so OK), a timestamp and an OK image.
Lines frame_fields() {
  Lines lines;
  for (int f = 0; f < kFrames; ++f) {
    lines.push_back({frame_key(f, "ImageToReferenceTransform"), numbers(image_to_reference(f))});
    if (f != 2) lines.push_back({frame_key(f, "ImageToReferenceTransformStatus"), "OK"});
    lines.push_back({frame_key(f, "ProbeToReferenceTransform"), numbers(probe_to_reference(f))});
    lines.push_back({frame_key(f, "ProbeToReferenceTransformStatus"), f == 1 ? "INVALID" : "OK"});
    lines.push_back({frame_key(f, "Timestamp"), f == 0 ? "12.5" : f == 1 ? "12.6" : "12.7"});
    lines.push_back({frame_key(f, "ImageStatus"), "OK"});
  }
  return lines;
}

Lines metaimage_lines() {
  Lines lines = {{"ObjectType", "Image"},
                 {"NDims", "3"},
                 {"AnatomicalOrientation", "RAI"},
                 {"BinaryData", "True"},
                 {"BinaryDataByteOrderMSB", "False"},
                 {"CompressedData", "False"},
                 {"DimSize", "4 3 3"},
                 {"ElementSpacing", "1 1 1"},
                 {"Kinds", "domain domain list"},
                 {"ElementType", "MET_UCHAR"},
                 {"UltrasoundImageOrientation", "MF"},
                 {"UltrasoundImageType", "BRIGHTNESS"}};
  for (Line& line : frame_fields()) lines.push_back(line);
  lines.push_back({"ElementDataFile", "LOCAL"});
  return lines;
}

Lines nrrd_fields() {
  return {{"type", "uint8"},         {"dimension", "3"},         {"space dimension", "2"},
          {"sizes", "4 3 3"},        {"kinds", "domain domain list"}, {"endian", "little"},
          {"encoding", "raw"},       {"space origin", "(0,0)"}};
}

std::string metaimage_text(const Lines& lines) {
  std::string text;
  for (const Line& line : lines) text += line.name + " = " + line.value + "\n";
  return text;
}

// NRRD: "field: value" lines, then "key:=value" lines, then the blank line.
std::string nrrd_text(const Lines& fields, const Lines& keys) {
  std::string text = "NRRD0004\n# Complete NRRD file format specification at:\n# http://teem.sourceforge.net/nrrd/format.html\n";
  for (const Line& line : fields) text += line.name + ": " + line.value + "\n";
  for (const Line& line : keys) text += line.name + ":=" + line.value + "\n";
  return text + "\n";
}

std::vector<std::uint8_t> zlib_compressed(const std::vector<std::uint8_t>& data) {
  uLongf size = compressBound(data.size());
  std::vector<std::uint8_t> out(size);
  REQUIRE(compress2(out.data(), &size, data.data(), data.size(), Z_BEST_COMPRESSION) == Z_OK);
  out.resize(size);
  return out;
}

std::vector<std::uint8_t> gzip_compressed(const std::vector<std::uint8_t>& data) {
  z_stream stream{};
  REQUIRE(deflateInit2(&stream, Z_BEST_COMPRESSION, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY) == Z_OK);
  std::vector<std::uint8_t> out(deflateBound(&stream, data.size()) + 32);
  std::vector<std::uint8_t> in = data;
  stream.next_in = in.data();
  stream.avail_in = static_cast<uInt>(in.size());
  stream.next_out = out.data();
  stream.avail_out = static_cast<uInt>(out.size());
  const int status = deflate(&stream, Z_FINISH);
  out.resize(stream.total_out);
  deflateEnd(&stream);
  REQUIRE(status == Z_STREAM_END);
  return out;
}

// A folder for this process's files, removed with everything in it.
class TempFolder {
 public:
  TempFolder() : path_(fs::temp_directory_path() / ("brainshift_plus_test_" + std::to_string(::getpid()))) {
    fs::create_directories(path_);
  }
  ~TempFolder() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  TempFolder(const TempFolder&) = delete;
  TempFolder& operator=(const TempFolder&) = delete;

  std::string write(const std::string& name, const std::string& header, const std::vector<std::uint8_t>& data) const {
    const std::string path = (path_ / name).string();
    std::ofstream out(path, std::ios::binary);
    out << header;
    out.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
    REQUIRE(out.good());
    return path;
  }
  std::string path(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

// The message of the error reading `path` throws, "" if none.
std::string error_of(const std::string& path, const PlusSequenceOptions& options = {}) {
  try {
    read_plus_sequence(path, options);
  } catch (const std::runtime_error& error) {
    return error.what();
  }
  return "";
}

// Geometry, pixels and timestamps of the test sequence, whatever the container.
void check_test_sequence(const PlusSequence& sequence) {
  CHECK(sequence.columns == kColumns);
  CHECK(sequence.rows == kRows);
  REQUIRE(sequence.frames.size() == kFrames);
  for (int f = 0; f < kFrames; ++f) {
    CAPTURE(f);
    const TrackedFrame& frame = sequence.frames[f];
    CHECK(frame.columns == kColumns);
    CHECK(frame.rows == kRows);
    REQUIRE(frame.pixels.size() == std::size_t{kColumns * kRows});
    for (int r = 0; r < kRows; ++r) {
      for (int c = 0; c < kColumns; ++c) CHECK(frame.pixels[r * kColumns + c] == pixel(f, r, c));
    }
  }
  CHECK(sequence.frames[0].timestamp_s == 12.5);
  CHECK(sequence.frames[1].timestamp_s == 12.6);
  CHECK(sequence.frames[2].timestamp_s == 12.7);
  CHECK(sequence.image_orientation == "MF");
  CHECK(sequence.image_type == "BRIGHTNESS");
  REQUIRE(sequence.transforms.size() == 2);
  CHECK(sequence.transforms.begin()->first == "ImageToReference");
  CHECK(std::next(sequence.transforms.begin())->first == "ProbeToReference");
  for (int f = 0; f < kFrames; ++f) {
    CAPTURE(f);
    CHECK(sequence.frames[f].image_to_reference_mm == image_to_reference(f));
    CHECK(sequence.frames[f].pose_valid);
    const PlusPose& probe = sequence.transforms.at("ProbeToReference")[f];
    CHECK(probe.matrix == probe_to_reference(f));
    CHECK(probe.valid == (f != 1));
  }
}

}  // namespace

TEST_CASE("a raw MetaImage sequence gives pixels, ImageToReference poses and timestamps", "[reconstruction][plus]") {
  TempFolder folder;
  const std::string path = folder.write("raw.seq.mha", metaimage_text(metaimage_lines()), test_pixels());
  const PlusSequence sequence = read_plus_sequence(path);
  check_test_sequence(sequence);
  CHECK(sequence.header.at("DimSize") == "4 3 3");
  CHECK(sequence.header.at("BinaryDataByteOrderMSB") == "False");
  CHECK(sequence.header.at("ElementSpacing") == "1 1 1");
  CHECK(sequence.header.count("UltrasoundImageOrientation") == 0);
  CHECK(sequence.header.count("Seq_Frame0000_Timestamp") == 0);
  CHECK(plus_transform_names(path) == std::vector<std::string>{"ImageToReference", "ProbeToReference"});
}

TEST_CASE("a transform chosen by name gives the frames its matrices and statuses", "[reconstruction][plus]") {
  TempFolder folder;
  const std::string path = folder.write("raw.igs.mha", metaimage_text(metaimage_lines()), test_pixels());
  PlusSequenceOptions options;
  options.transform = "ProbeToReference";
  const PlusSequence sequence = read_plus_sequence(path, options);
  REQUIRE(sequence.frames.size() == kFrames);
  for (int f = 0; f < kFrames; ++f) {
    CAPTURE(f);
    CHECK(sequence.frames[f].image_to_reference_mm == probe_to_reference(f));
    CHECK(sequence.frames[f].pose_valid == (f != 1));  // frame 1: ProbeToReferenceTransformStatus = INVALID
  }
}

TEST_CASE("an invalid transform status, image status or missing matrix makes the pose invalid",
          "[reconstruction][plus]") {
  TempFolder folder;
  Lines lines = metaimage_lines();
  set(lines, frame_key(0, "ImageToReferenceTransformStatus"), "INVALID");
  erase(lines, frame_key(1, "ImageToReferenceTransform"));
  set(lines, frame_key(2, "ImageStatus"), "INVALID");
  const PlusSequence sequence = read_plus_sequence(folder.write("statuses.mha", metaimage_text(lines), test_pixels()));
  REQUIRE(sequence.frames.size() == kFrames);
  CHECK_FALSE(sequence.frames[0].pose_valid);
  CHECK(sequence.frames[0].image_to_reference_mm == image_to_reference(0));
  CHECK_FALSE(sequence.frames[1].pose_valid);
  CHECK(sequence.frames[1].image_to_reference_mm == kIdentity4);
  CHECK_FALSE(sequence.frames[2].pose_valid);
  CHECK(sequence.frames[2].pixels[5] == pixel(2, 1, 1));  // an invalid image keeps its (blank) pixels
  CHECK(sequence.transforms.at("ImageToReference")[2].valid);
}

TEST_CASE("a compressed MetaImage sequence reads as the raw one", "[reconstruction][plus]") {
  TempFolder folder;
  const std::vector<std::uint8_t> compressed = zlib_compressed(test_pixels());
  Lines lines = metaimage_lines();
  set(lines, "CompressedData", "True");
  set(lines, "CompressedDataSize", std::to_string(compressed.size()) + "        ");  // PLUS pads it
  check_test_sequence(read_plus_sequence(folder.write("compressed.seq.mha", metaimage_text(lines), compressed)));
}

TEST_CASE("RGB frames read as one intensity: B-mode luminance, colour Doppler chroma", "[reconstruction][plus]") {
  TempFolder folder;
  // The test pixels as grey RGB, except pixel (0, 0) of every frame: a red flow colour.
  std::vector<std::uint8_t> rgb;
  for (const std::uint8_t v : test_pixels()) rgb.insert(rgb.end(), {v, v, v});
  for (int f = 0; f < kFrames; ++f) {
    const std::size_t first = static_cast<std::size_t>(3 * f * kRows * kColumns);
    rgb[first] = 200, rgb[first + 1] = 50, rgb[first + 2] = 50;
  }
  std::string path;
  SECTION("MetaImage, ElementNumberOfChannels 3") {
    Lines lines = metaimage_lines();
    set(lines, "ElementNumberOfChannels", "3");
    path = folder.write("rgb.igs.mha", metaimage_text(lines), rgb);
  }
  SECTION("NRRD, a first axis of 3 RGB-color components") {
    Lines fields = nrrd_fields();
    set(fields, "dimension", "4");
    set(fields, "sizes", "3 4 3 3");
    set(fields, "kinds", "RGB-color domain domain list");
    path = folder.write("rgb.igs.nrrd", nrrd_text(fields, frame_fields()), rgb);
  }
  PlusSequenceOptions options;
  const PlusSequence bmode = read_plus_sequence(path, options);
  options.channel = FrameChannel::kDoppler;
  const PlusSequence doppler = read_plus_sequence(path, options);
  REQUIRE(bmode.frames.size() == static_cast<std::size_t>(kFrames));
  for (int f = 0; f < kFrames; ++f) {
    const auto& b = bmode.frames[static_cast<std::size_t>(f)].pixels;
    const auto& d = doppler.frames[static_cast<std::size_t>(f)].pixels;
    REQUIRE(b.size() == static_cast<std::size_t>(kRows * kColumns));
    CHECK(b[0] == 95);   // (299 * 200 + 587 * 50 + 114 * 50 + 500) / 1000
    CHECK(d[0] == 150);  // 200 - 50
    for (int r = 0; r < kRows; ++r)
      for (int c = 0; c < kColumns; ++c) {
        if (r == 0 && c == 0) continue;
        REQUIRE(b[static_cast<std::size_t>(r * kColumns + c)] == pixel(f, r, c));  // grey keeps its value
        REQUIRE(d[static_cast<std::size_t>(r * kColumns + c)] == 0);              // and has no flow
      }
  }
}

TEST_CASE("a MetaImage sequence may be 4D with one slice", "[reconstruction][plus]") {
  TempFolder folder;
  Lines lines = metaimage_lines();
  set(lines, "NDims", "4");
  set(lines, "DimSize", "4 3 1 3");
  set(lines, "Kinds", "domain domain domain list");
  check_test_sequence(read_plus_sequence(folder.write("4d.seq.mha", metaimage_text(lines), test_pixels())));
}

TEST_CASE("NRRD sequences, raw and gzip, read as the MetaImage one", "[reconstruction][plus]") {
  TempFolder folder;
  SECTION("raw, with the MetaImage field names") {
    Lines keys = {{"UltrasoundImageOrientation", "MF"}, {"UltrasoundImageType", "BRIGHTNESS"}};
    for (Line& line : frame_fields()) keys.push_back(line);
    const PlusSequence sequence =
        read_plus_sequence(folder.write("raw.seq.nrrd", nrrd_text(nrrd_fields(), keys), test_pixels()));
    check_test_sequence(sequence);
    CHECK(sequence.header.at("space origin") == "(0,0)");
    CHECK(sequence.header.at("sizes") == "4 3 3");
  }
  SECTION("gzip, with the names PLUS writes in NRRD files") {
    Lines fields = nrrd_fields();
    set(fields, "encoding", "gzip");
    Lines keys = {{"ultrasound image orientation", "MF"}, {"ultrasound image type", "BRIGHTNESS"}};
    for (Line& line : frame_fields()) {
      if (line.name.ends_with("_ImageStatus")) line.name.replace(line.name.size() - 11, 11, "Status");
      keys.push_back(line);
    }
    set(keys, frame_key(2, "Status"), "INVALID");
    const std::string path = folder.write("gzip.igs.nrrd", nrrd_text(fields, keys), gzip_compressed(test_pixels()));
    PlusSequenceOptions options;
    options.transform = "ProbeToReference";
    const PlusSequence sequence = read_plus_sequence(path, options);
    CHECK(sequence.image_orientation == "MF");
    CHECK(sequence.image_type == "BRIGHTNESS");
    REQUIRE(sequence.frames.size() == kFrames);
    CHECK(sequence.frames[0].pose_valid);
    CHECK_FALSE(sequence.frames[1].pose_valid);  // ProbeToReferenceTransformStatus = INVALID
    CHECK_FALSE(sequence.frames[2].pose_valid);  // Status = INVALID
    CHECK(sequence.frames[2].image_to_reference_mm == probe_to_reference(2));
    CHECK(sequence.frames[2].pixels.back() == pixel(2, kRows - 1, kColumns - 1));
    CHECK(plus_transform_names(path) == std::vector<std::string>{"ImageToReference", "ProbeToReference"});
  }
}

TEST_CASE("a missing file or one of no known container is an error naming it", "[reconstruction][plus]") {
  TempFolder folder;
  const std::string missing = folder.path("missing.seq.mha");
  CHECK_THAT(error_of(missing), Contains(missing) && Contains("cannot open"));
  CHECK_THROWS_AS(plus_transform_names(missing), std::runtime_error);
  const std::string text = folder.write("notes.txt", "hello\nworld\n", {});
  CHECK_THAT(error_of(text), Contains(text) && Contains("unknown container"));
}

TEST_CASE("bad sequence files are errors naming the file and the problem", "[reconstruction][plus]") {
  TempFolder folder;
  Lines lines = metaimage_lines();
  std::vector<std::uint8_t> data = test_pixels();
  PlusSequenceOptions options;
  std::vector<std::string> expected;  // parts of the message

  SECTION("a truncated pixel block") {
    data.pop_back();
    expected = {"truncated", "35 of the 4 x 3 x 3 bytes"};
  }
  SECTION("a truncated zlib stream") {
    const std::vector<std::uint8_t> compressed = zlib_compressed(data);
    data.assign(compressed.begin(), compressed.begin() + static_cast<std::ptrdiff_t>(compressed.size() / 2));
    set(lines, "CompressedData", "True");
    expected = {"truncated"};
  }
  SECTION("a zlib stream missing only its checksum") {
    const std::vector<std::uint8_t> compressed = zlib_compressed(data);
    data.assign(compressed.begin(), compressed.end() - 4);
    set(lines, "CompressedData", "True");
    expected = {"truncated", "does not end"};
  }
  SECTION("DimSize claiming 100000 frames, before anything is allocated or read") {
    set(lines, "DimSize", "4 3 100000");
    expected = {"DimSize claims 100000 frames", "limit of 20000", "max_frames"};
  }
  SECTION("more pixel bytes than allowed") {
    options.max_bytes = 35;
    expected = {"4 x 3 x 3 bytes", "limit of 35", "max_bytes"};
  }
  SECTION("a bad DimSize") {
    set(lines, "DimSize", "4 0 3");
    expected = {"bad DimSize '4 0 3'"};
  }
  SECTION("ElementType MET_SHORT") {
    set(lines, "ElementType", "MET_SHORT");
    expected = {"ElementType MET_SHORT", "MET_UCHAR"};
  }
  SECTION("four channels") {
    set(lines, "ElementNumberOfChannels", "4");
    expected = {"ElementNumberOfChannels 4", "1, grey, or 3, RGB"};
  }
  SECTION("NDims 2") {
    set(lines, "NDims", "2");
    set(lines, "DimSize", "4 3");
    expected = {"NDims 2 is not supported"};
  }
  SECTION("frames not last") {
    set(lines, "Kinds", "list domain domain");
    expected = {"Kinds 'list domain domain'"};
  }
  SECTION("a transform with 15 numbers") {
    set(lines, frame_key(1, "ProbeToReferenceTransform"), "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0");
    expected = {"Seq_Frame0001_ProbeToReferenceTransform has 15 numbers"};
  }
  SECTION("a transform with a word among its numbers") {
    set(lines, frame_key(2, "ImageToReferenceTransform"), "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 one");
    expected = {"Seq_Frame0002_ImageToReferenceTransform", "'one' is not a finite number"};
  }
  SECTION("a frame field for a frame number >= N") {
    set(lines, "Seq_Frame3_Timestamp", "13");
    expected = {"Seq_Frame3_Timestamp is for frame 3", "DimSize gives 3 frames"};
  }
  SECTION("a malformed frame field") {
    set(lines, "Seq_FrameX_Timestamp", "13");
    expected = {"Seq_FrameX_Timestamp", "Seq_Frame<number>_<name>"};
  }
  SECTION("a requested transform that is absent") {
    options.transform = "StylusToReference";
    expected = {"no StylusToReference transform", "ImageToReference, ProbeToReference"};
  }
  SECTION("no ImageToReference transform and none requested") {
    for (int f = 0; f < kFrames; ++f) {
      erase(lines, frame_key(f, "ImageToReferenceTransform"));
      erase(lines, frame_key(f, "ImageToReferenceTransformStatus"));
    }
    expected = {"no ImageToReference transform", "the file has ProbeToReference", "PlusSequenceOptions::transform"};
  }
  SECTION("a separate data file") {
    set(lines, "ElementDataFile", "frames.raw");
    expected = {"frames.raw", "ElementDataFile"};
  }
  const std::string path = folder.write("bad.seq.mha", metaimage_text(lines), data);
  const std::string message = error_of(path, options);
  CAPTURE(message);
  CHECK_THAT(message, Contains(path));
  for (const std::string& part : expected) CHECK_THAT(message, Contains(part));
}

TEST_CASE("bad NRRD sequences are errors naming the file and the problem", "[reconstruction][plus]") {
  TempFolder folder;
  Lines fields = nrrd_fields();
  Lines keys = frame_fields();
  std::vector<std::uint8_t> data = test_pixels();
  std::string first_line = "NRRD0004";
  std::vector<std::string> expected;

  SECTION("type short") {
    set(fields, "type", "short");
    expected = {"type short"};
  }
  SECTION("a separate data file") {
    set(fields, "data file", "frames.raw");
    expected = {"frames.raw", "data file"};
  }
  SECTION("bzip2 encoding") {
    set(fields, "encoding", "bzip2");
    expected = {"encoding bzip2"};
  }
  SECTION("dimension 2") {
    set(fields, "dimension", "2");
    set(fields, "sizes", "4 3");
    expected = {"dimension 2 is not supported"};
  }
  SECTION("a truncated gzip stream") {
    set(fields, "encoding", "gzip");
    const std::vector<std::uint8_t> compressed = gzip_compressed(data);
    data.assign(compressed.begin(), compressed.begin() + static_cast<std::ptrdiff_t>(compressed.size() / 2));
    expected = {"truncated"};
  }
  SECTION("corrupt gzip data") {
    set(fields, "encoding", "gzip");
    expected = {"corrupt compressed pixel data"};  // raw bytes are not a gzip stream
  }
  SECTION("an unknown NRRD version") {
    first_line = "NRRD0009";
    expected = {"NRRD0009"};
  }
  std::string text = nrrd_text(fields, keys);
  text.replace(0, 8, first_line);
  const std::string path = folder.write("bad.seq.nrrd", text, data);
  const std::string message = error_of(path);
  CAPTURE(message);
  CHECK_THAT(message, Contains(path));
  for (const std::string& part : expected) CHECK_THAT(message, Contains(part));
}

namespace {

// Frames for the writer: 5 frames of 3 x 2 pixels spanning 0-255, timestamps f / 30 s
// after 1000 s (not exact in binary), transforms with numbers that need all 17 digits.
constexpr int kWriteFrames = 5;

std::vector<TrackedFrame> frames_to_write() {
  std::vector<TrackedFrame> frames(kWriteFrames);
  for (int f = 0; f < kWriteFrames; ++f) {
    frames[f].columns = 3;
    frames[f].rows = 2;
    for (int p = 0; p < 6; ++p) frames[f].pixels.push_back(static_cast<std::uint8_t>((53 * f + 47 * p) % 256));
    frames[f].timestamp_s = 1000 + f / 30.0;
  }
  return frames;
}

PlusTransforms transforms_to_write() {
  PlusTransforms transforms;
  for (int f = 0; f < kWriteFrames; ++f) {
    const double third = 1.0 / 3 + f, tiny = 1e-17 * (f + 1);
    transforms["ProbeToReference"].push_back({{third, -M_PI, tiny, -123456.789, 0.1, 0, 1, 2.0 / 7, 0, 0, 1, 1e300, 0, 0, 0, 1},
                                              f != 1 && f != 3});
    transforms["ImageToProbe"].push_back({{0.2, 0, 0, -12.3, 0, 0.2, 0, 0, 0, 0, 0.2, 0, 0, 0, 0, 1}, true});
  }
  return transforms;
}

std::string file_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// The message of the error write_plus_sequence throws, "" if none.
template <typename Error>
std::string write_error(const std::string& path, const std::vector<TrackedFrame>& frames, const PlusTransforms& transforms) {
  try {
    write_plus_sequence(path, frames, transforms);
  } catch (const Error& error) {
    return error.what();
  }
  return "";
}

}  // namespace

TEST_CASE("a written sequence reads back the same: pixels, transforms, statuses, timestamps", "[reconstruction][plus]") {
  const bool compress = GENERATE(false, true);
  CAPTURE(compress);
  TempFolder folder;
  const std::string path = folder.path(compress ? "written.igs.mha" : "written.seq.mha");
  const std::vector<TrackedFrame> frames = frames_to_write();
  const PlusTransforms transforms = transforms_to_write();
  PlusSequenceWriteOptions options;
  options.compress = compress;
  options.image_type = "BRIGHTNESS";
  write_plus_sequence(path, frames, transforms, options);

  PlusSequenceOptions read_options;
  read_options.transform = "ProbeToReference";
  const PlusSequence sequence = read_plus_sequence(path, read_options);
  CHECK(sequence.columns == 3);
  CHECK(sequence.rows == 2);
  CHECK(sequence.image_orientation == "MF");
  CHECK(sequence.image_type == "BRIGHTNESS");
  CHECK(sequence.header.at("CompressedData") == (compress ? "True" : "False"));
  REQUIRE(sequence.frames.size() == kWriteFrames);
  REQUIRE(sequence.transforms.size() == transforms.size());
  for (int f = 0; f < kWriteFrames; ++f) {
    CAPTURE(f);
    CHECK(sequence.frames[f].pixels == frames[f].pixels);
    CHECK(sequence.frames[f].timestamp_s == frames[f].timestamp_s);  // exact: shortest round-trip digits
    CHECK(sequence.frames[f].image_to_reference_mm == transforms.at("ProbeToReference")[f].matrix);
    CHECK(sequence.frames[f].pose_valid == transforms.at("ProbeToReference")[f].valid);
    for (const auto& [name, poses] : transforms) {
      CAPTURE(name);
      CHECK(sequence.transforms.at(name)[f].matrix == poses[f].matrix);
      CHECK(sequence.transforms.at(name)[f].valid == poses[f].valid);
    }
  }
}

TEST_CASE("a written sequence has PLUS's header fields and, compressed, one zlib stream of its size", "[reconstruction][plus]") {
  // Read here without read_plus_sequence, so that a mistake shared by the writer and the
  // reader shows.
  TempFolder folder;
  const std::string path = folder.path("fields.igs.mha");
  const std::vector<TrackedFrame> frames = frames_to_write();
  write_plus_sequence(path, frames, transforms_to_write());
  const std::string text = file_text(path);
  const std::string end_of_header = "ElementDataFile = LOCAL\n";
  const std::size_t data_start = text.find(end_of_header);
  REQUIRE(data_start != std::string::npos);
  const std::string header = text.substr(0, data_start + end_of_header.size());
  for (const char* line : {"ObjectType = Image\n", "NDims = 3\n", "DimSize = 3 2 5\n", "ElementType = MET_UCHAR\n",
                           "CompressedData = True\n", "UltrasoundImageOrientation = MF\n",
                           "Seq_Frame0000_ProbeToReferenceTransformStatus = OK\n",
                           "Seq_Frame0001_ProbeToReferenceTransformStatus = INVALID\n",
                           "Seq_Frame0004_ImageToProbeTransform = 0.2 0 0 -12.3 0 0.2 0 0 0 0 0.2 0 0 0 0 1\n",
                           "Seq_Frame0004_ImageStatus = OK\n", "Seq_Frame0000_Timestamp = 1000\n"}) {
    CAPTURE(line);
    CHECK(header.find(line) != std::string::npos);
  }
  CHECK(header.find("UltrasoundImageType") == std::string::npos);  // none asked for
  const std::string data = text.substr(header.size());
  CHECK(header.find("CompressedDataSize = " + std::to_string(data.size()) + "\n") != std::string::npos);
  std::vector<std::uint8_t> pixels(3 * 2 * kWriteFrames + 1);
  uLongf size = pixels.size();
  REQUIRE(uncompress(pixels.data(), &size, reinterpret_cast<const Bytef*>(data.data()), data.size()) == Z_OK);
  REQUIRE(size == 3 * 2 * kWriteFrames);
  for (int f = 0; f < kWriteFrames; ++f) {
    CHECK(std::equal(frames[f].pixels.begin(), frames[f].pixels.end(), pixels.begin() + 6 * f));
  }
}

TEST_CASE("writing to an unwritable path is a runtime error naming the file", "[reconstruction][plus]") {
  TempFolder folder;
  const std::string in_missing_folder = folder.path("no/such/folder/x.igs.mha");
  CHECK_THAT(write_error<std::runtime_error>(in_missing_folder, frames_to_write(), transforms_to_write()),
             Contains(in_missing_folder) && Contains("cannot open the file for writing"));
  const std::string a_folder = folder.path("");
  CHECK_THAT(write_error<std::runtime_error>(a_folder, frames_to_write(), transforms_to_write()), Contains(a_folder));
}

TEST_CASE("writing bad frames or transforms is an invalid argument naming the problem", "[reconstruction][plus]") {
  TempFolder folder;
  const std::string path = folder.path("bad.igs.mha");
  CHECK_THAT(write_error<std::invalid_argument>(path, {}, {}), Contains(path) && Contains("no frames"));
  std::vector<TrackedFrame> frames = frames_to_write();
  frames[2].columns = 2;
  CHECK_THAT(write_error<std::invalid_argument>(path, frames, transforms_to_write()), Contains("frame 2 is 2 x 2"));
  frames = frames_to_write();
  frames[3].pixels.pop_back();
  CHECK_THAT(write_error<std::invalid_argument>(path, frames, transforms_to_write()), Contains("frame 3 has 5 pixels"));
  PlusTransforms transforms = transforms_to_write();
  transforms["ProbeToReference"].pop_back();
  CHECK_THAT(write_error<std::invalid_argument>(path, frames_to_write(), transforms),
             Contains("transform ProbeToReference has 4 poses for 5 frames"));
  transforms = transforms_to_write();
  transforms["Probe To Reference"] = transforms["ImageToProbe"];
  CHECK_THAT(write_error<std::invalid_argument>(path, frames_to_write(), transforms), Contains("'Probe To Reference'"));
  transforms = transforms_to_write();
  transforms["ImageToProbe"][1].matrix[3] = std::nan("");
  CHECK_THAT(write_error<std::invalid_argument>(path, frames_to_write(), transforms),
             Contains("transform ImageToProbe of frame 1 has a non-finite number"));
  CHECK_FALSE(fs::exists(path));  // nothing written
}
