// `brainshift validate --suite short` as CI runs it: every row filled, and a rerun after an
// interrupted run computes only what is missing.
#include "tests/cli/cli_fixture.h"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

using namespace brainshift::cli_testing;
namespace fs = std::filesystem;

namespace {

std::string text_of(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

int count(const std::string& text, const std::string& what) {
  int n = 0;
  for (auto at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("the short validation suite fills every row, and resumes computing only the missing ones", "[cli][validate]") {
  const fs::path out = work_folder() / "validate-short";
  fs::create_directories(work_folder());
  const Outcome first = run_brainshift({"validate", "--suite", "short", "--out", out.string(), "--no-elastix"}, "validate-1");
  INFO(first.log);
  REQUIRE(first.status == 0);
  CHECK(first.log.find("10 rows computed, 0 cached") != std::string::npos);
  const std::string table = text_of(out / "validation.csv");
  CHECK(count(table, "\n") == 1 + 2 * 5);  // header, 2 cases x 5 rows: ours, rigid, elastix, two ceilings
  // The ceiling registers the true vessels in the view through the same solve.
  CHECK(count(table, ",ours-true-vessels,converged,") + count(table, ",ours-true-vessels,max_steps,") +
            count(table, ",ours-true-vessels,stopped,") ==
        2);
  CHECK(first.log.find("ours-true-vessels (a ceiling: the true vessels in the US view") != std::string::npos);
  CHECK(count(table, ",ours-shown-vessels,converged,") + count(table, ",ours-shown-vessels,max_steps,") +
            count(table, ",ours-shown-vessels,stopped,") ==
        2);
  CHECK(first.log.find("ours-shown-vessels (a ceiling: the true vessels where the Doppler shows them)") !=
        std::string::npos);
  CHECK(count(table, ",ours,converged,") + count(table, ",ours,max_steps,") + count(table, ",ours,stopped,") == 2);
  CHECK(count(table, ",rigid,done,") == 2);
  CHECK(count(table, ",elastix,not run") == 2);
  CHECK(count(table, "missing") == 0);
  CHECK(fs::exists(out / "validation.md"));
  // The phantoms' true trees have points_before: every row has its vessel-tree-in-view score.
  CHECK(count(table, ",,,\n") == 0);
  CHECK(first.log.find("; vessel tree in US view ") != std::string::npos);

  // As if killed during one row: that row is gone and a partial file lies beside it.
  const fs::path row = out / "results" / "ellipsoid-s1-frontal-right-fe.ours.json";
  REQUIRE(fs::exists(row));
  fs::remove(row);
  std::ofstream(row.string() + ".partial") << "{\"status\": ";
  const Outcome second = run_brainshift({"validate", "--suite", "short", "--out", out.string(), "--no-elastix"}, "validate-2");
  INFO(second.log);
  REQUIRE(second.status == 0);
  CHECK(second.log.find("1 rows computed, 9 cached") != std::string::npos);
  CHECK(second.log.find("phantom") == std::string::npos);  // cases and models came from the cache
  CHECK(text_of(out / "validation.csv").find("missing") == std::string::npos);
  CHECK(fs::exists(row));

  const Outcome other = run_brainshift(
      {"validate", "--suite", "short", "--out", out.string(), "--no-elastix", "--set", "solver.max_steps=5"}, "validate-4");
  CHECK(other.status != 0);
  CHECK(other.log.find("holds rows made with other parameters") != std::string::npos);

  const Outcome unknown = run_brainshift({"validate", "--suite", "huge", "--out", out.string()}, "validate-3");
  CHECK(unknown.status != 0);
  CHECK(unknown.log.find("unknown suite 'huge' (known: default, short)") != std::string::npos);
}
