// `brainshift register` and `brainshift evaluate` on the ellipsoid phantom as a user runs
// them: the biomechanical registration corrects most of the tumor shift and part of the
// vessel shift, and ends below the rigid baseline on both. Tolerances: measured 72% of the
// tumor and 52% of the vessel shift corrected (default configuration, seed 1; the rigid
// baseline makes both worse on this case); the checks ask for half of the tumor shift and
// a quarter of the vessel shift.
#include "tests/cli/cli_fixture.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <string>

using namespace brainshift::cli_testing;

TEST_CASE("register corrects the ellipsoid phantom's shift and beats the rigid baseline", "[cli]") {
  const std::string case_dir = phantom_case().string();
  REQUIRE(run_brainshift({"register", "--case", case_dir}, "register").status == 0);
  REQUIRE(run_brainshift({"register", "--case", case_dir, "--method", "rigid"}, "register-rigid").status == 0);
  const Outcome scored = run_brainshift({"evaluate", "--case", case_dir, "--json"}, "evaluate");
  REQUIRE(scored.status == 0);
  // The log holds spdlog lines around the JSON object.
  const auto begin = scored.log.find('{'), end = scored.log.rfind('}');
  REQUIRE(begin != std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(scored.log.substr(begin, end - begin + 1));
  INFO(j.dump(2));
  CHECK(j["tumor_after_mm"].get<double>() < 0.5 * j["tumor_before_mm"].get<double>());
  CHECK(j["vessel_after_mm"].get<double>() < 0.75 * j["vessel_before_mm"].get<double>());
  CHECK(j["tumor_after_mm"].get<double>() < j["tumor_rigid_mm"].get<double>());
  CHECK(j["vessel_after_mm"].get<double>() < j["vessel_rigid_mm"].get<double>());
}
