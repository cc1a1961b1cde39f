// XmlElement: the root element of a small XML text, name and attributes only.
//
// Enough XML for the PLUS command convention (<Command Name="..." .../> and
// <CommandReply Name="..." Status="SUCCESS|FAIL" Message="..."/>): an optional <?xml ...?>
// prolog, comments skipped, one root element whose attributes are read (single or double
// quotes; the five predefined entities and &#N; / &#xN; decoded). Child elements and text
// are kept unparsed in `inner`. Malformed input throws ProtocolError naming the position.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace brainshift::protocol {

struct XmlElement {
  std::string name;
  std::vector<std::pair<std::string, std::string>> attributes;
  std::string inner;  // raw text between the start and end tags ("" if self-closing)

  std::optional<std::string> attribute(std::string_view key) const;
};

XmlElement parse_xml_element(std::string_view text);
std::string write_xml_element(const XmlElement& element);  // self-closing if inner is empty
std::string xml_escape(std::string_view text);

}  // namespace brainshift::protocol
