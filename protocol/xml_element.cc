#include "protocol/xml_element.h"

#include <cctype>

#include "protocol/error.h"

namespace brainshift::protocol {
namespace {

bool is_name_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' || c == ':';
}

class Parser {
 public:
  explicit Parser(std::string_view s) : s_(s) {}

  XmlElement root() {
    skip_misc();
    expect('<');
    XmlElement e;
    e.name = name("element name");
    for (;;) {
      skip_space();
      if (peek() == '/') {
        ++pos_;
        expect('>');
        break;
      }
      if (peek() == '>') {
        ++pos_;
        const std::string end = "</" + e.name;
        const std::size_t close = s_.rfind(end);
        if (close == std::string_view::npos || close < pos_) fail("no end tag </" + e.name + ">");
        e.inner = std::string(s_.substr(pos_, close - pos_));
        pos_ = close + end.size();
        skip_space();
        expect('>');
        break;
      }
      std::string key = name("attribute name");
      skip_space();
      expect('=');
      skip_space();
      const char quote = peek();
      if (quote != '"' && quote != '\'') fail("attribute '" + key + "' value is not quoted");
      ++pos_;
      const std::size_t end = s_.find(quote, pos_);
      if (end == std::string_view::npos) fail("attribute '" + key + "' value is not closed");
      e.attributes.emplace_back(std::move(key), unescape(s_.substr(pos_, end - pos_)));
      pos_ = end + 1;
    }
    skip_misc();
    if (pos_ != s_.size()) fail("text after the root element");
    return e;
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw ProtocolError("XML: " + why + " at position " + std::to_string(pos_));
  }
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  void skip_space() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  // Whitespace, <?...?> prologs and <!-- --> comments.
  void skip_misc() {
    for (;;) {
      skip_space();
      if (s_.substr(pos_, 2) == "<?") {
        const std::size_t end = s_.find("?>", pos_);
        if (end == std::string_view::npos) fail("unclosed <?");
        pos_ = end + 2;
      } else if (s_.substr(pos_, 4) == "<!--") {
        const std::size_t end = s_.find("-->", pos_);
        if (end == std::string_view::npos) fail("unclosed comment");
        pos_ = end + 3;
      } else {
        return;
      }
    }
  }
  std::string name(const char* what) {
    const std::size_t start = pos_;
    while (pos_ < s_.size() && is_name_char(s_[pos_])) ++pos_;
    if (pos_ == start) fail(std::string("expected ") + what);
    return std::string(s_.substr(start, pos_ - start));
  }
  std::string unescape(std::string_view v) const {
    std::string out;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (v[i] != '&') {
        out += v[i];
        continue;
      }
      const std::size_t semi = v.find(';', i);
      if (semi == std::string_view::npos) fail("unterminated entity in an attribute value");
      const std::string_view ent = v.substr(i + 1, semi - i - 1);
      if (ent == "amp") out += '&';
      else if (ent == "lt") out += '<';
      else if (ent == "gt") out += '>';
      else if (ent == "quot") out += '"';
      else if (ent == "apos") out += '\'';
      else if (ent.size() > 1 && ent[0] == '#') {
        const bool hex = ent[1] == 'x' || ent[1] == 'X';
        const std::string_view digits = ent.substr(hex ? 2 : 1);
        unsigned long code = 0;
        if (digits.empty() || digits.size() > 6) fail("bad character reference &" + std::string(ent) + ";");
        for (char c : digits) {
          const int d = std::isdigit(static_cast<unsigned char>(c)) ? c - '0'
                        : (hex && std::isxdigit(static_cast<unsigned char>(c)))
                            ? std::tolower(static_cast<unsigned char>(c)) - 'a' + 10 : -1;
          if (d < 0) fail("bad character reference &" + std::string(ent) + ";");
          code = code * (hex ? 16 : 10) + static_cast<unsigned long>(d);
        }
        if (code == 0 || code > 0x7f) fail("character reference &" + std::string(ent) + "; is not ASCII");
        out += static_cast<char>(code);
      } else {
        fail("unknown entity &" + std::string(ent) + ";");
      }
      i = semi;
    }
    return out;
  }

  std::string_view s_;
  std::size_t pos_ = 0;
};

}  // namespace

std::optional<std::string> XmlElement::attribute(std::string_view key) const {
  for (const auto& [k, v] : attributes) {
    if (k == key) return v;
  }
  return std::nullopt;
}

XmlElement parse_xml_element(std::string_view text) { return Parser(text).root(); }

std::string xml_escape(std::string_view text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string write_xml_element(const XmlElement& e) {
  std::string out = "<" + e.name;
  for (const auto& [k, v] : e.attributes) out += " " + k + "=\"" + xml_escape(v) + "\"";
  if (e.inner.empty()) return out + " />";
  return out + ">" + e.inner + "</" + e.name + ">";
}

}  // namespace brainshift::protocol
