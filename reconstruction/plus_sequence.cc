#include "reconstruction/plus_sequence.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <climits>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <set>
#include <stdexcept>
#include <string_view>

namespace brainshift {
namespace {

// A header line may be long (3D Slicer writes all N index values on one line) but a file
// without line breaks is not a sequence: stop there.
constexpr std::size_t kMaxLineBytes = std::size_t{16} << 20;
constexpr std::string_view kFramePrefix = "Seq_Frame";
constexpr std::array<std::string_view, 2> kOrientationFields = {"UltrasoundImageOrientation",
                                                                "ultrasound image orientation"};
constexpr std::array<std::string_view, 2> kImageTypeFields = {"UltrasoundImageType", "ultrasound image type"};

enum class Container { kMetaImage, kNrrd };
enum class Encoding { kRaw, kZlib, kGzip };  // kZlib: MetaImage CompressedData; kGzip: NRRD gzip

[[noreturn]] void fail(const std::string& path, const std::string& problem) {
  throw std::runtime_error("PLUS sequence '" + path + "': " + problem);
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

std::string trim(std::string_view text) {
  while (!text.empty() && is_space(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
  return std::string(text);
}

std::vector<std::string> split_words(std::string_view text) {
  std::vector<std::string> words;
  std::size_t i = 0;
  while (i < text.size()) {
    while (i < text.size() && is_space(text[i])) ++i;
    const std::size_t start = i;
    while (i < text.size() && !is_space(text[i])) ++i;
    if (i > start) words.emplace_back(text.substr(start, i - start));
  }
  return words;
}

bool iequals(std::string_view a, std::string_view b) {
  return std::ranges::equal(a, b, [](char x, char y) {
    const auto lower = [](char c) { return c >= 'A' && c <= 'Z' ? static_cast<char>(c - 'A' + 'a') : c; };
    return lower(x) == lower(y);
  });
}

bool is_one_of(std::string_view name, const std::array<std::string_view, 2>& names) {
  return std::ranges::find(names, name) != names.end();
}

// The whole text as an integer or a finite number (std::from_chars: locale-independent).
bool parse_int(std::string_view text, std::int64_t& value) {
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  return !text.empty() && error == std::errc() && end == text.data() + text.size();
}

bool parse_number(std::string_view text, double& value) {
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  return !text.empty() && error == std::errc() && end == text.data() + text.size() && std::isfinite(value);
}

// PLUS's rule for every status field: OK (any case) is OK, anything else is invalid.
bool is_ok(const std::string& status) { return iequals(trim(status), "OK"); }

// "ProbeToReferenceTransform" with suffix "Transform" -> "ProbeToReference"; "" if the name
// does not end with the suffix or has nothing before it.
std::string_view before_suffix(std::string_view name, std::string_view suffix) {
  if (name.size() <= suffix.size() || !name.ends_with(suffix)) return {};
  return name.substr(0, name.size() - suffix.size());
}

std::string preview(const std::string& line) { return line.size() <= 80 ? line : line.substr(0, 80) + "..."; }

// One line without its "\n" or "\r\n"; false at the end of the file. Read through the
// stream buffer so that the pixel data can follow in the same stream.
bool read_line(std::istream& in, std::string& line, const std::string& path) {
  line.clear();
  std::streambuf& buffer = *in.rdbuf();
  for (;;) {
    const int c = buffer.sbumpc();
    if (c == std::char_traits<char>::eof()) {
      if (line.empty()) return false;
      break;
    }
    if (c == '\n') break;
    if (line.size() == kMaxLineBytes) fail(path, "a header line is longer than 16 MiB (not a sequence file?)");
    line.push_back(static_cast<char>(c));
  }
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return true;
}

// Seq_Frame<frame>_<name> = <value>, e.g. frame 12, name "ProbeToReferenceTransform".
struct FrameField {
  std::string key;  // the whole field name, for messages
  std::int64_t frame = 0;
  std::string name;
  std::string value;
};

struct Header {
  Container container = Container::kMetaImage;
  std::map<std::string, std::string> fields;  // the non-frame fields; a field given twice: the last counts (as PLUS)
  std::vector<FrameField> frame_fields;       // in file order
};

void add_field(Header& header, const std::string& name, const std::string& value, const std::string& path) {
  if (!name.starts_with(kFramePrefix)) {
    header.fields[name] = value;
    return;
  }
  const std::string_view rest = std::string_view(name).substr(kFramePrefix.size());
  const std::size_t underscore = rest.find('_');
  FrameField field{name, 0, "", value};
  if (underscore == std::string_view::npos || underscore + 1 == rest.size() ||
      !std::ranges::all_of(rest.substr(0, underscore), [](char c) { return c >= '0' && c <= '9'; }) ||
      !parse_int(rest.substr(0, underscore), field.frame)) {
    fail(path, "frame field '" + preview(name) + "' is not Seq_Frame<number>_<name>");
  }
  field.name = std::string(rest.substr(underscore + 1));
  header.frame_fields.push_back(std::move(field));
}

// Reads the header and leaves `in` at the first byte of the pixel data.
Header read_header(std::istream& in, const std::string& path) {
  Header header;
  std::string line;
  if (!read_line(in, line, path)) fail(path, "the file is empty (or not a file)");

  if (line.starts_with("NRRD")) {
    header.container = Container::kNrrd;
    if (line.size() != 8 || !line.starts_with("NRRD000") || line[7] < '1' || line[7] > '5') {
      fail(path, "unsupported NRRD version '" + preview(line) + "' (NRRD0001 to NRRD0005)");
    }
    // "field: value" and "key:=value" lines, "#" comments, a blank line before the data.
    for (;;) {
      if (!read_line(in, line, path)) fail(path, "the NRRD header has no blank line, so no pixel data follows it");
      if (line.empty()) return header;
      if (line.front() == '#') continue;
      const std::size_t key_end = line.find(":=");
      const std::size_t field_end = line.find(": ");
      if (key_end == std::string::npos && field_end == std::string::npos) {
        fail(path, "NRRD header line '" + preview(line) + "' is neither 'field: value' nor 'key:=value'");
      }
      const std::size_t end = std::min(key_end, field_end);
      const std::string name = trim(std::string_view(line).substr(0, end));
      if (name == "data file" || name == "datafile") {
        fail(path, "the pixels are in a separate file '" + trim(std::string_view(line).substr(end + 2)) +
                       "' (data file); only data in the sequence file itself is supported");
      }
      add_field(header, name, trim(std::string_view(line).substr(end + 2)), path);
    }
  }

  // MetaImage: "Key = Value" lines, the last one ElementDataFile.
  header.container = Container::kMetaImage;
  if (line.find('=') == std::string::npos) {
    fail(path, "unknown container: neither NRRD (a NRRD000x first line) nor MetaImage (Key = Value lines)");
  }
  do {
    if (trim(line).empty()) continue;
    const std::size_t equals = line.find('=');
    if (equals == std::string::npos) fail(path, "MetaImage header line '" + preview(line) + "' has no '='");
    const std::string name = trim(std::string_view(line).substr(0, equals));
    add_field(header, name, trim(std::string_view(line).substr(equals + 1)), path);
    if (name == "ElementDataFile") return header;
  } while (read_line(in, line, path));
  fail(path, "the MetaImage header has no ElementDataFile line, so no pixel data follows it");
}

// Where and how the pixels are stored.
struct Layout {
  std::string sizes_field;  // "DimSize" or "sizes", for messages
  int columns = 0;
  int rows = 0;
  std::int64_t frames = 0;
  int channels = 1;  // 3: RGB, interleaved (MetaImage ElementNumberOfChannels)
  Encoding encoding = Encoding::kRaw;
  std::int64_t compressed_bytes = -1;  // MetaImage CompressedDataSize; -1: up to the end of the file
};

const std::string* find_field(const Header& header, const std::string& name) {
  const auto it = header.fields.find(name);
  return it == header.fields.end() ? nullptr : &it->second;
}

const std::string& require_field(const Header& header, const std::string& name, const std::string& path) {
  const std::string* value = find_field(header, name);
  if (value == nullptr) fail(path, "the header has no " + name + " field");
  return *value;
}

// dimension 3 with sizes W H N, or 4 with W H 1 N; kinds (optional) domain ... domain list|time.
void read_sizes(const Header& header, const std::string& dimension_field, const std::string& sizes_field,
                const std::string& kinds_field, const std::string& path, Layout& layout) {
  const std::string& dimension = require_field(header, dimension_field, path);
  std::int64_t dimensions = 0;
  if (!parse_int(dimension, dimensions) || (dimensions != 3 && dimensions != 4)) {
    fail(path, dimension_field + " " + dimension +
                   " is not supported: a sequence has 3 dimensions (columns, rows, frames), or 4 with one slice");
  }
  const std::string& sizes_text = require_field(header, sizes_field, path);
  const std::vector<std::string> words = split_words(sizes_text);
  std::vector<std::int64_t> sizes(words.size());
  bool good = static_cast<std::int64_t>(words.size()) == dimensions;
  for (std::size_t i = 0; good && i < words.size(); ++i) good = parse_int(words[i], sizes[i]);
  good = good && sizes[0] >= 1 && sizes[0] <= INT_MAX && sizes[1] >= 1 && sizes[1] <= INT_MAX &&
         sizes.back() >= 0 && (dimensions == 3 || sizes[2] == 1);
  if (!good) {
    fail(path, "bad " + sizes_field + " '" + sizes_text + "': expected " + (dimensions == 3 ? "W H N" : "W H 1 N") +
                   " with W, H >= 1 and N >= 0");
  }
  if (const std::string* kinds_text = find_field(header, kinds_field)) {
    const std::vector<std::string> kinds = split_words(*kinds_text);
    bool frames_last = static_cast<std::int64_t>(kinds.size()) == dimensions &&
                       (iequals(kinds.back(), "list") || iequals(kinds.back(), "time"));
    for (std::size_t i = 0; frames_last && i + 1 < kinds.size(); ++i) frames_last = iequals(kinds[i], "domain");
    if (!frames_last) {
      fail(path, kinds_field + " '" + *kinds_text + "' is not supported: expected domain ... domain list (frames last)");
    }
  }
  layout.sizes_field = sizes_field;
  layout.columns = static_cast<int>(sizes[0]);
  layout.rows = static_cast<int>(sizes[1]);
  layout.frames = sizes.back();
}

Layout metaimage_layout(const Header& header, const std::string& path) {
  Layout layout;
  if (const std::string* object = find_field(header, "ObjectType"); object != nullptr && *object != "Image") {
    fail(path, "ObjectType " + *object + " is not Image");
  }
  read_sizes(header, "NDims", "DimSize", "Kinds", path, layout);
  if (const std::string& type = require_field(header, "ElementType", path); type != "MET_UCHAR") {
    fail(path, "ElementType " + type + " is not supported (only MET_UCHAR, 8-bit pixels)");
  }
  if (const std::string* channels = find_field(header, "ElementNumberOfChannels"); channels != nullptr) {
    if (*channels == "3") {
      layout.channels = 3;
    } else if (*channels != "1") {
      fail(path, "ElementNumberOfChannels " + *channels + " is not supported (1, grey, or 3, RGB)");
    }
  }
  if (const std::string* binary = find_field(header, "BinaryData"); binary != nullptr && !iequals(*binary, "True")) {
    fail(path, "BinaryData " + *binary + " is not supported (only binary pixel data)");
  }
  // Always there: it ends the header.
  if (const std::string& file = require_field(header, "ElementDataFile", path); !iequals(file, "LOCAL")) {
    fail(path, "the pixels are in a separate file '" + file +
                   "' (ElementDataFile); only LOCAL (in the sequence file itself) is supported");
  }
  if (const std::string* compressed = find_field(header, "CompressedData")) {
    if (iequals(*compressed, "True")) {
      layout.encoding = Encoding::kZlib;
    } else if (!iequals(*compressed, "False")) {
      fail(path, "CompressedData " + *compressed + " is neither True nor False");
    }
  }
  if (const std::string* size = find_field(header, "CompressedDataSize");
      size != nullptr && layout.encoding == Encoding::kZlib) {
    if (!parse_int(*size, layout.compressed_bytes) || layout.compressed_bytes < 0) {
      fail(path, "bad CompressedDataSize '" + *size + "'");
    }
  }
  return layout;
}

Layout nrrd_layout(const Header& header, const std::string& path) {
  Layout layout;
  if (const std::string& type = require_field(header, "type", path);
      type != "uint8" && type != "uchar" && type != "unsigned char" && type != "uint8_t") {
    fail(path, "type " + type + " is not supported (only uint8, 8-bit pixels)");
  }
  // RGB frames: a first axis of 3 components, of kind RGB-color, 3-color or vector (as PLUS
  // writes colour sequences). The geometry is read from the other axes.
  const std::string* kinds_text = find_field(header, "kinds");
  const std::vector<std::string> kinds = kinds_text ? split_words(*kinds_text) : std::vector<std::string>{};
  const std::vector<std::string> sizes = split_words(require_field(header, "sizes", path));
  if (!kinds.empty() && (iequals(kinds[0], "RGB-color") || iequals(kinds[0], "3-color") || iequals(kinds[0], "vector"))) {
    if (sizes.empty() || sizes[0] != "3") {
      fail(path, "kinds '" + *kinds_text + "' has a component axis of size " + (sizes.empty() ? "?" : sizes[0]) +
                     "; only 3 (RGB) is supported");
    }
    Header pixel_axes = header;
    std::int64_t dimensions = 0;
    if (!parse_int(require_field(header, "dimension", path), dimensions)) fail(path, "bad dimension");
    pixel_axes.fields["dimension"] = std::to_string(dimensions - 1);
    const auto join_from_second = [](const std::vector<std::string>& words) {
      std::string out;
      for (std::size_t i = 1; i < words.size(); ++i) out += (i > 1 ? " " : "") + words[i];
      return out;
    };
    pixel_axes.fields["sizes"] = join_from_second(sizes);
    pixel_axes.fields["kinds"] = join_from_second(kinds);
    read_sizes(pixel_axes, "dimension", "sizes", "kinds", path, layout);
    layout.channels = 3;
  } else {
    read_sizes(header, "dimension", "sizes", "kinds", path, layout);
  }
  const std::string& encoding = require_field(header, "encoding", path);
  if (encoding == "gzip" || encoding == "gz") {
    layout.encoding = Encoding::kGzip;
  } else if (encoding != "raw") {
    fail(path, "encoding " + encoding + " is not supported (raw or gzip)");
  }
  for (const std::string name : {"line skip", "byte skip"}) {
    if (const std::string* skip = find_field(header, name); skip != nullptr && *skip != "0") {
      fail(path, name + " " + *skip + " is not supported");
    }
  }
  return layout;
}

Layout layout_of(const Header& header, const std::string& path) {
  return header.container == Container::kNrrd ? nrrd_layout(header, path) : metaimage_layout(header, path);
}

std::ifstream open(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, "cannot open the file");
  return in;
}

std::string join(const std::vector<std::string>& names) {
  std::string text;
  for (const std::string& name : names) text += (text.empty() ? "" : ", ") + name;
  return text;
}

Matrix4Rows parse_matrix(const FrameField& field, const std::string& path) {
  const std::vector<std::string> words = split_words(field.value);
  if (words.size() != 16) {
    fail(path, field.key + " has " + std::to_string(words.size()) + " numbers; a transform has 16 (4x4, row by row)");
  }
  Matrix4Rows matrix{};
  for (std::size_t i = 0; i < 16; ++i) {
    if (!parse_number(words[i], matrix[i])) fail(path, field.key + ": '" + words[i] + "' is not a finite number");
  }
  return matrix;
}

// Frame fields into the sequence (frames already sized to N): timestamps, image statuses
// (into pose_valid, for now) and every transform with its statuses.
void apply_frame_fields(const Header& header, const Layout& layout, PlusSequence& sequence, const std::string& path) {
  const std::int64_t n = layout.frames;
  std::map<std::string, std::vector<bool>> status_ok;  // by transform name, per frame
  for (const FrameField& field : header.frame_fields) {
    if (field.frame >= n) {
      fail(path, field.key + " is for frame " + std::to_string(field.frame) + " but " + layout.sizes_field + " gives " +
                     std::to_string(n) + " frames");
    }
    const auto f = static_cast<std::size_t>(field.frame);
    if (field.name == "Timestamp") {
      if (!parse_number(field.value, sequence.frames[f].timestamp_s)) {
        fail(path, field.key + ": '" + field.value + "' is not a number of seconds");
      }
    } else if (field.name == "ImageStatus" || field.name == "Status") {
      sequence.frames[f].pose_valid = is_ok(field.value);
    } else if (const std::string_view status_of = before_suffix(field.name, "TransformStatus"); !status_of.empty()) {
      std::vector<bool>& ok = status_ok[std::string(status_of)];
      if (ok.empty()) ok.assign(n, true);
      ok[f] = is_ok(field.value);
    } else if (const std::string_view transform = before_suffix(field.name, "Transform"); !transform.empty()) {
      std::vector<PlusPose>& poses = sequence.transforms[std::string(transform)];
      if (poses.empty()) poses.resize(n);
      poses[f] = {parse_matrix(field, path), true};
    }
  }
  for (auto& [name, poses] : sequence.transforms) {
    const auto statuses = status_ok.find(name);
    if (statuses == status_ok.end()) continue;
    for (std::size_t f = 0; f < poses.size(); ++f) poses[f].valid = poses[f].valid && statuses->second[f];
  }
}

// Inflates the zlib (MetaImage) or gzip (NRRD) stream that follows the header, reading at
// most `limit` bytes of the file (-1: up to its end).
class Inflater {
 public:
  Inflater(std::istream& in, Encoding encoding, std::int64_t limit, const std::string& path)
      : in_(in), limit_(limit), path_(path) {
    if (inflateInit2(&stream_, encoding == Encoding::kGzip ? 16 + MAX_WBITS : MAX_WBITS) != Z_OK) {
      fail(path, "cannot start zlib");
    }
  }
  ~Inflater() { inflateEnd(&stream_); }
  Inflater(const Inflater&) = delete;
  Inflater& operator=(const Inflater&) = delete;

  // Writes the next bytes of the stream to out[0, size); returns how many it wrote (fewer
  // at the end of the stream or of the input).
  std::size_t fill(std::uint8_t* out, std::size_t size) {
    std::size_t done = 0;
    while (done < size && !ended_) {
      if (stream_.avail_in == 0 && !refill()) break;
      const std::size_t asked = std::min<std::size_t>(size - done, UINT_MAX);
      stream_.next_out = out + done;
      stream_.avail_out = static_cast<uInt>(asked);
      const int status = inflate(&stream_, Z_NO_FLUSH);
      done += asked - stream_.avail_out;
      if (status == Z_STREAM_END) {
        ended_ = true;
      } else if (status != Z_OK) {
        fail(path_, "corrupt compressed pixel data (zlib: " +
                        (stream_.msg != nullptr ? std::string(stream_.msg) : "error " + std::to_string(status)) + ")");
      }
    }
    return done;
  }
  // The stream's end was reached (zlib has then checked its checksum).
  bool ended() const { return ended_; }

 private:
  bool refill() {
    std::int64_t wanted = static_cast<std::int64_t>(input_.size());
    if (limit_ >= 0) wanted = std::min(wanted, limit_ - consumed_);
    if (wanted <= 0) return false;
    in_.read(input_.data(), wanted);
    const std::streamsize got = in_.gcount();
    consumed_ += got;
    stream_.next_in = reinterpret_cast<Bytef*>(input_.data());
    stream_.avail_in = static_cast<uInt>(got);
    return got > 0;
  }

  std::istream& in_;
  const std::int64_t limit_;
  const std::string& path_;
  z_stream stream_{};
  std::vector<char> input_ = std::vector<char>(std::size_t{1} << 16);
  std::int64_t consumed_ = 0;
  bool ended_ = false;
};

// Frame after frame, straight into each frame's pixels (no second copy of the block); an
// RGB frame through one frame's buffer, mapped to one intensity (frame_intensity.h).
void read_pixels(std::istream& in, const Layout& layout, PlusSequence& sequence, FrameChannel channel,
                 const std::string& path) {
  const std::size_t pixels = static_cast<std::size_t>(layout.columns) * static_cast<std::size_t>(layout.rows);
  const std::size_t frame_bytes = pixels * static_cast<std::size_t>(layout.channels);
  std::vector<std::uint8_t> rgb(layout.channels == 3 ? frame_bytes : 0);
  std::optional<Inflater> inflater;
  if (layout.encoding != Encoding::kRaw) inflater.emplace(in, layout.encoding, layout.compressed_bytes, path);
  const std::string block = std::to_string(layout.columns) + " x " + std::to_string(layout.rows) + " x " +
                            std::to_string(layout.frames) + (layout.channels == 3 ? " x 3" : "") + " bytes";
  std::int64_t total = 0;
  for (TrackedFrame& frame : sequence.frames) {
    frame.pixels.resize(pixels);
    std::uint8_t* target = layout.channels == 3 ? rgb.data() : frame.pixels.data();
    std::size_t got = 0;
    if (inflater) {
      got = inflater->fill(target, frame_bytes);
    } else {
      in.read(reinterpret_cast<char*>(target), static_cast<std::streamsize>(frame_bytes));
      got = static_cast<std::size_t>(in.gcount());
    }
    if (layout.channels == 3 && got == frame_bytes) frame.pixels = intensity_from_rgb(rgb.data(), pixels, channel);
    total += static_cast<std::int64_t>(got);
    if (got < frame_bytes) {
      fail(path, std::string("truncated pixel data: ") + (inflater ? "the compressed data inflates to " : "the file has ") +
                     std::to_string(total) + " of the " + block + " (" + layout.sizes_field + ")");
    }
  }
  if (inflater) {
    std::uint8_t extra = 0;
    if (inflater->fill(&extra, 1) == 1) fail(path, "the compressed pixel data holds more than the " + block);
    if (!inflater->ended()) fail(path, "truncated pixel data: the compressed stream does not end");
  }
}

}  // namespace

PlusSequence read_plus_sequence(const std::string& path, const PlusSequenceOptions& options) {
  std::ifstream in = open(path);
  const Header header = read_header(in, path);
  const Layout layout = layout_of(header, path);

  // Limits, before allocating anything.
  if (layout.frames > options.max_frames) {
    fail(path, layout.sizes_field + " claims " + std::to_string(layout.frames) + " frames, more than the limit of " +
                   std::to_string(options.max_frames) + " (PlusSequenceOptions::max_frames)");
  }
  const std::int64_t frame_bytes = std::int64_t{layout.columns} * layout.rows * layout.channels;
  if (frame_bytes > options.max_bytes || layout.frames > options.max_bytes / frame_bytes) {
    fail(path, layout.sizes_field + " claims " + std::to_string(layout.columns) + " x " + std::to_string(layout.rows) +
                   " x " + std::to_string(layout.frames) + (layout.channels == 3 ? " x 3" : "") +
                   " bytes, more than the limit of " +
                   std::to_string(options.max_bytes) + " (PlusSequenceOptions::max_bytes)");
  }

  PlusSequence sequence;
  sequence.columns = layout.columns;
  sequence.rows = layout.rows;
  for (const auto& [name, value] : header.fields) {
    if (is_one_of(name, kOrientationFields)) {
      sequence.image_orientation = value;
    } else if (is_one_of(name, kImageTypeFields)) {
      sequence.image_type = value;
    } else {
      sequence.header[name] = value;
    }
  }
  sequence.frames.resize(static_cast<std::size_t>(layout.frames));
  for (TrackedFrame& frame : sequence.frames) {
    frame.columns = layout.columns;
    frame.rows = layout.rows;
  }
  apply_frame_fields(header, layout, sequence, path);

  const std::string chosen = options.transform.empty() ? "ImageToReference" : options.transform;
  const auto poses = sequence.transforms.find(chosen);
  if (poses == sequence.transforms.end()) {
    std::vector<std::string> names;
    for (const auto& [name, unused] : sequence.transforms) names.push_back(name);
    fail(path, "no " + chosen + " transform (Seq_FrameNNNN_" + chosen + "Transform); the file has " +
                   (names.empty() ? "no transforms" : join(names)) +
                   (options.transform.empty() ? " (choose one with PlusSequenceOptions::transform)" : ""));
  }
  for (std::size_t f = 0; f < sequence.frames.size(); ++f) {
    TrackedFrame& frame = sequence.frames[f];
    frame.image_to_reference_mm = poses->second[f].matrix;
    frame.pose_valid = frame.pose_valid && poses->second[f].valid;
  }

  read_pixels(in, layout, sequence, options.channel, path);
  return sequence;
}

std::vector<std::string> plus_transform_names(const std::string& path) {
  std::ifstream in = open(path);
  const Header header = read_header(in, path);
  layout_of(header, path);
  std::set<std::string> names;
  for (const FrameField& field : header.frame_fields) {
    if (const std::string_view name = before_suffix(field.name, "Transform"); !name.empty()) names.emplace(name);
  }
  return {names.begin(), names.end()};
}

namespace {

[[noreturn]] void bad_argument(const std::string& path, const std::string& problem) {
  throw std::invalid_argument("PLUS sequence '" + path + "': " + problem);
}

// The shortest text that std::from_chars (the reader) turns back into the same double.
std::string exact_number(double value) {
  std::array<char, 32> text{};
  const auto [end, error] = std::to_chars(text.data(), text.data() + text.size(), value);
  return std::string(text.data(), end);
}

std::string frame_prefix(std::size_t frame) {
  std::array<char, 32> number{};
  std::snprintf(number.data(), number.size(), "%04zu", frame);
  return std::string(kFramePrefix) + number.data() + "_";
}

void check_frames(const std::vector<TrackedFrame>& frames, const PlusTransforms& transforms,
                  const PlusSequenceWriteOptions& options, const std::string& path) {
  if (frames.empty()) bad_argument(path, "no frames to write");
  const int columns = frames.front().columns, rows = frames.front().rows;
  if (columns < 1 || rows < 1) bad_argument(path, "frame 0 has " + std::to_string(columns) + " x " + std::to_string(rows) + " pixels");
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const TrackedFrame& frame = frames[f];
    if (frame.columns != columns || frame.rows != rows) {
      bad_argument(path, "frame " + std::to_string(f) + " is " + std::to_string(frame.columns) + " x " +
                             std::to_string(frame.rows) + ", frame 0 " + std::to_string(columns) + " x " + std::to_string(rows));
    }
    if (frame.pixels.size() != static_cast<std::size_t>(columns) * static_cast<std::size_t>(rows)) {
      bad_argument(path, "frame " + std::to_string(f) + " has " + std::to_string(frame.pixels.size()) + " pixels, not " +
                             std::to_string(columns) + " x " + std::to_string(rows));
    }
    if (!std::isfinite(frame.timestamp_s)) bad_argument(path, "frame " + std::to_string(f) + " has a non-finite timestamp");
  }
  for (const auto& [name, poses] : transforms) {
    if (name.empty() || !std::ranges::all_of(name, [](char c) {
          return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
        })) {
      bad_argument(path, "transform name '" + preview(name) + "' is not letters, digits and '_'");
    }
    if (poses.size() != frames.size()) {
      bad_argument(path, "transform " + name + " has " + std::to_string(poses.size()) + " poses for " +
                             std::to_string(frames.size()) + " frames");
    }
    for (std::size_t f = 0; f < poses.size(); ++f) {
      if (!std::ranges::all_of(poses[f].matrix, [](double x) { return std::isfinite(x); })) {
        bad_argument(path, "transform " + name + " of frame " + std::to_string(f) + " has a non-finite number");
      }
    }
  }
  for (const auto& [field, value] : {std::pair{"UltrasoundImageOrientation", &options.image_orientation},
                                     std::pair{"UltrasoundImageType", &options.image_type}}) {
    if (value->find_first_of("\r\n") != std::string::npos) bad_argument(path, std::string(field) + " has a line break");
  }
}

// Deflates the frames' pixels, frame after frame, into one zlib stream.
class Deflater {
 public:
  explicit Deflater(const std::string& path) : path_(path) {
    if (deflateInit(&stream_, Z_DEFAULT_COMPRESSION) != Z_OK) fail(path, "cannot start zlib");
  }
  ~Deflater() { deflateEnd(&stream_); }
  Deflater(const Deflater&) = delete;
  Deflater& operator=(const Deflater&) = delete;

  void add(const std::vector<std::uint8_t>& bytes) {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const std::size_t piece = std::min<std::size_t>(bytes.size() - done, UINT_MAX);
      stream_.next_in = const_cast<Bytef*>(bytes.data() + done);
      stream_.avail_in = static_cast<uInt>(piece);
      run(Z_NO_FLUSH);
      done += piece;
    }
  }
  std::string finish() {
    run(Z_FINISH);
    return std::move(out_);
  }

 private:
  // Deflates until the input is used up (Z_NO_FLUSH) or the stream has ended (Z_FINISH).
  void run(int flush) {
    for (;;) {
      const std::size_t used = out_.size();
      out_.resize(used + chunk_);
      stream_.next_out = reinterpret_cast<Bytef*>(out_.data() + used);
      stream_.avail_out = static_cast<uInt>(chunk_);
      const int status = deflate(&stream_, flush);
      out_.resize(used + chunk_ - stream_.avail_out);
      if (status == Z_STREAM_ERROR) fail(path_, "zlib could not compress the pixels");
      if (flush == Z_FINISH ? status == Z_STREAM_END : stream_.avail_in == 0 && stream_.avail_out != 0) return;
    }
  }

  const std::string& path_;
  z_stream stream_{};
  std::string out_;
  const std::size_t chunk_ = std::size_t{1} << 16;
};

}  // namespace

void write_plus_sequence(const std::string& path, const std::vector<TrackedFrame>& frames, const PlusTransforms& transforms,
                         const PlusSequenceWriteOptions& options) {
  check_frames(frames, transforms, options, path);
  std::string compressed;
  if (options.compress) {
    Deflater deflater(path);
    for (const TrackedFrame& frame : frames) deflater.add(frame.pixels);
    compressed = deflater.finish();
  }

  std::string header = "ObjectType = Image\nNDims = 3\nAnatomicalOrientation = RAI\nBinaryData = True\n"
                       "BinaryDataByteOrderMSB = False\nCenterOfRotation = 0 0 0\n";
  header += std::string("CompressedData = ") + (options.compress ? "True" : "False") + "\n";
  if (options.compress) header += "CompressedDataSize = " + std::to_string(compressed.size()) + "\n";
  header += "DimSize = " + std::to_string(frames.front().columns) + " " + std::to_string(frames.front().rows) + " " +
            std::to_string(frames.size()) + "\n";
  header += "ElementNumberOfChannels = 1\nElementSpacing = 1 1 1\nElementType = MET_UCHAR\nKinds = domain domain list\n"
            "Offset = 0 0 0\nTransformMatrix = 1 0 0 0 1 0 0 0 1\n";
  if (!options.image_orientation.empty()) header += "UltrasoundImageOrientation = " + options.image_orientation + "\n";
  if (!options.image_type.empty()) header += "UltrasoundImageType = " + options.image_type + "\n";
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const std::string prefix = frame_prefix(f);
    for (const auto& [name, poses] : transforms) {
      header.append(prefix).append(name).append("Transform =");
      for (double value : poses[f].matrix) header.append(1, ' ').append(exact_number(value));
      header.append("\n").append(prefix).append(name).append("TransformStatus = ");
      header.append(poses[f].valid ? "OK" : "INVALID").append("\n");
    }
    header.append(prefix).append("Timestamp = ").append(exact_number(frames[f].timestamp_s)).append("\n");
    header.append(prefix).append("ImageStatus = OK\n");
  }
  header += "ElementDataFile = LOCAL\n";

  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) fail(path, "cannot open the file for writing");
  out << header;
  if (options.compress) {
    out.write(compressed.data(), static_cast<std::streamsize>(compressed.size()));
  } else {
    for (const TrackedFrame& frame : frames) {
      out.write(reinterpret_cast<const char*>(frame.pixels.data()), static_cast<std::streamsize>(frame.pixels.size()));
    }
  }
  out.close();
  if (!out) fail(path, "cannot write the file (disk full?)");
}

}  // namespace brainshift
