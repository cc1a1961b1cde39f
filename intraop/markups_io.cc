#include "intraop/markups_io.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

namespace brainshift {
namespace {

enum class Frame { kRas, kLps };

Eigen::RowVector3d to_ras(Frame frame, double x, double y, double z) {
  return frame == Frame::kLps ? Eigen::RowVector3d(-x, -y, z) : Eigen::RowVector3d(x, y, z);
}

Positions to_positions(const std::vector<Eigen::RowVector3d>& rows) {
  Positions p(static_cast<Eigen::Index>(rows.size()), 3);
  for (std::size_t i = 0; i < rows.size(); ++i) p.row(static_cast<Eigen::Index>(i)) = rows[i];
  return p;
}

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return "";
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

// A finite number filling the whole (trimmed) field, else nullopt-like false.
bool parse_number(const std::string& field, double* value) {
  const std::string t = trim(field);
  if (t.empty()) return false;
  const char* end = t.data() + t.size();
  const auto [ptr, ec] = std::from_chars(t.data(), end, *value);
  return ec == std::errc() && ptr == end && std::isfinite(*value);
}

// ----- JSON -----

[[noreturn]] void json_error(const std::string& source, const std::string& path, const std::string& what) {
  throw std::invalid_argument(source + ": " + path + " " + what);
}

}  // namespace

MarkupsPointList parse_markups_json(const std::string& text, const std::string& source) {
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::invalid_argument(source + ": not valid JSON (" + e.what() + ")");
  }
  if (!doc.is_object() || !doc.contains("markups") || !doc["markups"].is_array()) {
    json_error(source, "markups", "must be an array (not a Slicer markups file?)");
  }
  MarkupsPointList list;
  list.source = source;
  std::vector<Eigen::RowVector3d> rows;
  const auto& markups = doc["markups"];
  for (std::size_t m = 0; m < markups.size(); ++m) {
    const std::string mpath = "markups[" + std::to_string(m) + "]";
    const auto& markup = markups[m];
    if (!markup.is_object()) json_error(source, mpath, "must be an object");
    Frame frame = Frame::kLps;  // the schema's default
    if (markup.contains("coordinateSystem")) {
      const auto& cs = markup["coordinateSystem"];
      const std::string value = cs.is_string() ? cs.get<std::string>() : cs.dump();
      if (value == "RAS") {
        frame = Frame::kRas;
      } else if (value != "LPS") {
        json_error(source, mpath + ".coordinateSystem", "is " + value + ", expected \"LPS\" or \"RAS\"");
      }
    }
    double scale_to_mm = 1.0;
    if (markup.contains("coordinateUnits")) {
      const auto& u = markup["coordinateUnits"];
      const nlohmann::json& code = u.is_array() && !u.empty() ? u[0] : u;
      const std::string unit = code.is_string() ? code.get<std::string>() : code.dump();
      if (unit == "um") {
        scale_to_mm = 1e-3;
      } else if (unit != "mm") {
        json_error(source, mpath + ".coordinateUnits", "is " + unit + ", expected \"mm\" or \"um\"");
      }
    }
    if (!markup.contains("controlPoints")) continue;
    const auto& points = markup["controlPoints"];
    if (!points.is_array()) json_error(source, mpath + ".controlPoints", "must be an array");
    for (std::size_t p = 0; p < points.size(); ++p) {
      const std::string ppath = mpath + ".controlPoints[" + std::to_string(p) + "]";
      const auto& point = points[p];
      if (!point.is_object()) json_error(source, ppath, "must be an object");
      if (point.contains("positionStatus")) {
        const auto& st = point["positionStatus"];
        const std::string status = st.is_string() ? st.get<std::string>() : st.dump();
        if (status == "undefined" || status == "preview") {
          ++list.skipped_unplaced;
          continue;
        }
        if (status != "defined") {
          json_error(source, ppath + ".positionStatus", "is " + status + ", expected defined, preview or undefined");
        }
      }
      std::string label;
      if (point.contains("label")) {
        if (!point["label"].is_string()) json_error(source, ppath + ".label", "must be a string");
        label = point["label"].get<std::string>();
      }
      if (!point.contains("position")) json_error(source, ppath + ".position", "is missing");
      const auto& pos = point["position"];
      if (!pos.is_array() || pos.size() != 3 || !pos[0].is_number() || !pos[1].is_number() || !pos[2].is_number()) {
        json_error(source, ppath + ".position", "must be an array of 3 numbers, got " + pos.dump());
      }
      const double x = pos[0].get<double>(), y = pos[1].get<double>(), z = pos[2].get<double>();
      rows.push_back(scale_to_mm * to_ras(frame, x, y, z));
      list.labels.push_back(label);
    }
  }
  list.points_ras_mm = to_positions(rows);
  return list;
}

namespace {

// ----- FCSV -----

// Splits one CSV row; a field starting with '"' is quoted, "" inside it is a quote.
std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  bool quoted = false, in_quotes = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (in_quotes) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field.push_back('"');
        ++i;
      } else if (c == '"') {
        in_quotes = false;
      } else {
        field.push_back(c);
      }
    } else if (c == ',') {
      fields.push_back(quoted ? field : trim(field));
      field.clear();
      quoted = false;
    } else if (c == '"' && trim(field).empty() && !quoted) {
      field.clear();
      quoted = in_quotes = true;
    } else {
      field.push_back(c);
    }
  }
  fields.push_back(quoted ? field : trim(field));
  return fields;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

MarkupsPointList parse_markups_fcsv(const std::string& text, const std::string& source) {
  MarkupsPointList list;
  list.source = source;
  std::vector<Eigen::RowVector3d> rows;
  bool have_frame = false;
  Frame frame = Frame::kRas;
  int column_x = 1, column_y = 2, column_z = 3, column_label = 11;  // Slicer 4.x layout
  std::istringstream in(text);
  std::string line;
  int line_number = 0;
  auto fail = [&](const std::string& what) -> void {
    throw std::invalid_argument(source + " line " + std::to_string(line_number) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (trim(line).empty()) continue;
    if (line[0] == '#') {
      const std::string body = trim(line.substr(1));
      const auto eq = body.find('=');
      if (eq == std::string::npos) continue;
      const std::string key = lower(trim(body.substr(0, eq)));
      const std::string value = trim(body.substr(eq + 1));
      if (key == "coordinatesystem") {
        if (value == "RAS" || value == "0") {
          frame = Frame::kRas;
        } else if (value == "LPS" || value == "1") {
          frame = Frame::kLps;
        } else {
          fail("CoordinateSystem = '" + value + "', expected RAS, LPS, 0 (RAS) or 1 (LPS)");
        }
        have_frame = true;
      } else if (key == "columns") {
        const std::vector<std::string> names = split_csv(value);
        column_x = column_y = column_z = column_label = -1;
        for (std::size_t c = 0; c < names.size(); ++c) {
          const std::string n = lower(names[c]);
          if (n == "x") column_x = static_cast<int>(c);
          if (n == "y") column_y = static_cast<int>(c);
          if (n == "z") column_z = static_cast<int>(c);
          if (n == "label") column_label = static_cast<int>(c);
        }
        if (column_x < 0 || column_y < 0 || column_z < 0) fail("columns = '" + value + "' lacks x, y or z");
      }
      continue;
    }
    if (!have_frame) {
      fail("a point before any '# CoordinateSystem = RAS|LPS' line: the frame of the coordinates is unknown");
    }
    const std::vector<std::string> fields = split_csv(line);
    double xyz[3];
    const int columns[3] = {column_x, column_y, column_z};
    const char* names[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      if (columns[a] >= static_cast<int>(fields.size())) {
        fail(std::to_string(fields.size()) + " fields, no column " + std::to_string(columns[a] + 1) + " (" + names[a] +
             ")");
      }
      if (!parse_number(fields[columns[a]], &xyz[a])) {
        fail(std::string("field ") + names[a] + " = '" + fields[columns[a]] + "' is not a finite number");
      }
    }
    rows.push_back(to_ras(frame, xyz[0], xyz[1], xyz[2]));
    list.labels.push_back(column_label >= 0 && column_label < static_cast<int>(fields.size()) ? fields[column_label]
                                                                                              : std::string());
  }
  list.points_ras_mm = to_positions(rows);
  return list;
}

MarkupsPointList read_markups(const std::filesystem::path& path) {
  const std::string name = path.string();
  const std::string ext = lower(path.extension().string());
  if (ext != ".json" && ext != ".fcsv") {
    throw std::invalid_argument(name + ": unknown markups format '" + ext + "' (expected .mrk.json, .json or .fcsv)");
  }
  std::ifstream file(path, std::ios::binary);
  if (!file) throw std::runtime_error(name + ": cannot open markups file");
  std::ostringstream content;
  content << file.rdbuf();
  if (file.bad()) throw std::runtime_error(name + ": read error");
  return ext == ".fcsv" ? parse_markups_fcsv(content.str(), name) : parse_markups_json(content.str(), name);
}

LabelPairs pair_by_label(const MarkupsPointList& first, const MarkupsPointList& second) {
  auto index_of = [](const MarkupsPointList& list) {
    std::map<std::string, int> index;
    for (std::size_t i = 0; i < list.labels.size(); ++i) {
      const std::string& label = list.labels[i];
      if (label.empty()) {
        throw std::invalid_argument(list.source + ": point " + std::to_string(i) +
                                    " has no label, cannot pair by label");
      }
      if (!index.emplace(label, static_cast<int>(i)).second) {
        throw std::invalid_argument(list.source + ": label '" + label + "' is used by more than one point");
      }
    }
    return index;
  };
  const auto first_index = index_of(first);
  const auto second_index = index_of(second);
  LabelPairs pairs;
  std::vector<Eigen::RowVector3d> a, b;
  for (std::size_t i = 0; i < first.labels.size(); ++i) {
    const auto it = second_index.find(first.labels[i]);
    if (it == second_index.end()) {
      pairs.only_in_first.push_back(first.labels[i]);
      continue;
    }
    pairs.labels.push_back(first.labels[i]);
    a.push_back(first.points_ras_mm.row(static_cast<Eigen::Index>(i)));
    b.push_back(second.points_ras_mm.row(it->second));
  }
  for (const std::string& label : second.labels) {
    if (!first_index.count(label)) pairs.only_in_second.push_back(label);
  }
  pairs.first_ras_mm = to_positions(a);
  pairs.second_ras_mm = to_positions(b);
  return pairs;
}

}  // namespace brainshift
