#include <catch2/catch.hpp>

#include "server/case_id.h"

using namespace brainshift::server;

TEST_CASE("case ids are single directory names: letters, digits, _ and - only", "[case_id]") {
  CHECK(is_valid_case_id("colin27"));
  CHECK(is_valid_case_id("patient_03-left"));
  CHECK(is_valid_case_id(std::string(kCaseIdMaxLength, 'a')));
  for (const char* bad : {"", ".", "..", "../etc", "a/b", "a\\b", "/abs", ".hidden", "a b", "a.b", "x\n"}) {
    CAPTURE(bad);
    CHECK_FALSE(is_valid_case_id(bad));
    CHECK_THROWS_AS(check_case_id(bad), std::invalid_argument);
  }
  CHECK_FALSE(is_valid_case_id(std::string("a\0b", 3)));
  CHECK_FALSE(is_valid_case_id(std::string(kCaseIdMaxLength + 1, 'a')));
}

TEST_CASE("a refused case id names the offending character and its position", "[case_id]") {
  CHECK_THROWS_WITH(check_case_id("../etc"), Catch::Contains("'.' at position 0"));
  CHECK_THROWS_WITH(check_case_id("ab/c"), Catch::Contains("'/' at position 2"));
  CHECK_THROWS_WITH(check_case_id(std::string(70, 'x')), Catch::Contains("70 characters"));
}
