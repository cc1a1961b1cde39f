#include "server/case_id.h"

#include <stdexcept>

namespace brainshift::server {
namespace {

bool allowed(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-';
}

std::string printable(std::string_view id) {
  std::string out;
  for (char c : id.substr(0, 80)) {
    out += (c >= 32 && c < 127) ? c : '?';
  }
  return out;
}

}  // namespace

bool is_valid_case_id(std::string_view id) {
  if (id.empty() || id.size() > kCaseIdMaxLength) return false;
  for (char c : id) {
    if (!allowed(c)) return false;
  }
  return true;
}

void check_case_id(std::string_view id) {
  if (id.empty()) throw std::invalid_argument("case id is empty");
  if (id.size() > kCaseIdMaxLength) {
    throw std::invalid_argument("case id '" + printable(id) + "' has " + std::to_string(id.size()) +
                                " characters, more than " + std::to_string(kCaseIdMaxLength));
  }
  for (std::size_t i = 0; i < id.size(); ++i) {
    if (!allowed(id[i])) {
      throw std::invalid_argument("case id '" + printable(id) + "' has character '" +
                                  printable(id.substr(i, 1)) + "' at position " + std::to_string(i) +
                                  " (allowed: A-Z a-z 0-9 _ -)");
    }
  }
}

}  // namespace brainshift::server
