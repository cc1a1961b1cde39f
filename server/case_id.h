// Case identifiers: the names under which the case store keeps a patient's model.
//
// A case id is 1 to 64 characters from [A-Za-z0-9_-] (the regex ^[A-Za-z0-9_-]{1,64}$):
// no dot, slash, backslash, space or NUL, so an id is always a single directory name
// inside the store and can never name ".", "..", an absolute path or a hidden file.
#pragma once

#include <string>
#include <string_view>

namespace brainshift::server {

inline constexpr std::size_t kCaseIdMaxLength = 64;

bool is_valid_case_id(std::string_view id);
// Throws std::invalid_argument naming the id and the first offending character.
void check_case_id(std::string_view id);

}  // namespace brainshift::server
