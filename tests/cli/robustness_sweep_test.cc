// `brainshift sweep robustness` on the ellipsoid phantom: both grids write their labelled
// columns, and a draw that cannot be registered counts as failed (no correction), not as a
// result.
#include "tests/cli/cli_fixture.h"

#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

using namespace brainshift::cli_testing;
namespace fs = std::filesystem;

TEST_CASE("sweep robustness: the extraction grid counts a threshold no voxel reaches as failed draws", "[cli][sweep]") {
  const fs::path out = work_folder() / "robustness-extraction";
  const Outcome run = run_brainshift({"sweep", "robustness", "--case", phantom_case().string(), "--grid", "extraction",
                                      "--threshold-factors", "1,1000", "--out", out.string()},
                                     "robustness-extraction");
  INFO(run.log);
  REQUIRE(run.status == 0);
  CHECK(run.log.find("no voxel reaches the threshold") != std::string::npos);
  const auto rows = read_csv(out / "robustness_extraction.csv");
  REQUIRE(rows.size() == 4);  // 2 factors x 2 methods
  for (const auto& row : rows) {
    CHECK(row.at("grid") == "extraction");
    CHECK(row.at("draws") == "1");
    const bool unreachable = std::stod(row.at("threshold_factor")) == 1000;
    CAPTURE(row.at("method"), row.at("threshold_factor"));
    CHECK(row.at("failed_draws") == (unreachable ? "1" : "0"));
    // A failed draw is no correction: the preop error.
    if (unreachable) CHECK(std::stod(row.at("vessel_mm")) == std::stod(row.at("vessel_before_mm")));
  }
  // At the automatic threshold our method corrects the phantom's shift.
  CHECK(rows[0].at("method") == "biomechanical");
  CHECK(std::stod(rows[0].at("tumor_mm")) < std::stod(rows[0].at("tumor_before_mm")));
}

TEST_CASE("sweep robustness: the truth-skeleton grid labels its rows and counts its draws", "[cli][sweep]") {
  const fs::path out = work_folder() / "robustness-truth";
  const Outcome run = run_brainshift({"sweep", "robustness", "--case", phantom_case().string(), "--removed", "0",
                                      "--added", "0", "--draws", "2", "--out", out.string()},
                                     "robustness-truth");
  INFO(run.log);
  REQUIRE(run.status == 0);
  const auto rows = read_csv(out / "robustness.csv");
  REQUIRE(rows.size() == 2);
  for (const auto& row : rows) {
    CHECK(row.at("grid") == "truth_skeleton");
    CHECK(row.at("draws") == "2");
    CHECK(row.at("failed_draws") == "0");
    CHECK_NOTHROW(std::stoi(row.at("unconverged_draws")));
    // The phantom's tree has points_before: the nodes in the US view are scored too.
    CHECK(std::stod(row.at("vessel_view_before_mm")) > 0);
  }
  CHECK(rows[0].at("method") == "biomechanical");
  CHECK(rows[1].at("method") == "rigid");
  // With the true tree as the US vessels, our correction lowers the error on it.
  CHECK(std::stod(rows[0].at("vessel_view_mm")) < std::stod(rows[0].at("vessel_view_before_mm")));
}
