// `brainshift sweep localization` on the ellipsoid phantom: the US moved out of the brain
// is flagged and pre-aligned, left in place it is not, and the two readings of the error
// are scored from the same field.
#include "tests/cli/cli_fixture.h"

#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

using namespace brainshift::cli_testing;
namespace fs = std::filesystem;

TEST_CASE("sweep localization: a probe lifted out of the brain is flagged and pre-aligned, the data in place are not",
          "[cli][sweep]") {
  const fs::path out = work_folder() / "localization";
  const Outcome run = run_brainshift(
      {"sweep", "localization", "--case", phantom_case().string(), "--offsets-mm", "0,12", "--out", out.string()},
      "localization");
  INFO(run.log);
  REQUIRE(run.status == 0);
  const auto rows = read_csv(out / "localization_runs.csv");
  REQUIRE(rows.size() == 6);  // 2 offsets x 3 methods
  const auto row = [&](const std::string& offset, const std::string& method) {
    for (const auto& r : rows)
      if (r.at("offset_mm") == offset && r.at("method") == method) return r;
    FAIL("no row " << offset << " " << method);
    return rows.front();
  };
  // In place, the phantom's footprint lies inside the brain (it sank): nothing flagged, and
  // both readings of a zero offset are the same score.
  for (const std::string method : {"ours", "ours-follow"}) {
    const auto r = row("0", method);
    CAPTURE(method, r.at("footprint_elevation_mm"));
    CHECK(std::stod(r.at("footprint_elevation_mm")) < 0);
    CHECK(r.at("suspected") == "0");
    CHECK(r.at("prealigned") == "0");
    CHECK(r.at("status") == "converged");
    CHECK(r.at("vessel_e_mm") == r.at("vessel_mm"));
    CHECK(r.at("vessel_before_e_mm") == r.at("vessel_before_mm"));
  }
  // 12 mm out along the craniotomy normal, the footprint lies outside the brain surface by
  // the offset less the sag: flagged; pre-aligned at the defaults, not with
  // intraop.rigid_prealign=0.
  const auto lifted = row("12", "ours"), followed = row("12", "ours-follow");
  CAPTURE(lifted.at("footprint_elevation_mm"));
  CHECK(std::stod(lifted.at("footprint_elevation_mm")) ==
        Approx(std::stod(row("0", "ours").at("footprint_elevation_mm")) + 12).margin(1.0));
  CHECK(lifted.at("suspected") == "1");
  CHECK(lifted.at("prealigned") == "1");
  CHECK(followed.at("suspected") == "1");
  CHECK(followed.at("prealigned") == "0");
  CHECK(lifted.at("status") == "converged");
  // Read as a patient registration error, the pre-aligned result follows the data and
  // undoes more of the error than the one that does not pre-align.
  CHECK(std::stod(lifted.at("vessel_e_mm")) < std::stod(followed.at("vessel_e_mm")));
  CHECK(std::stod(lifted.at("vessel_e_mm")) < std::stod(lifted.at("vessel_before_e_mm")));
  // The rigid method has no footprint: no elevation, never flagged.
  CHECK(row("12", "rigid").at("footprint_elevation_mm").empty());
  CHECK(row("12", "rigid").at("suspected") == "0");
  // Rigid ICP follows a rigid offset of its data: under that reading it scores as without it.
  CHECK(std::stod(row("12", "rigid").at("vessel_e_mm")) == Approx(std::stod(row("0", "rigid").at("vessel_mm"))).margin(0.2));
}

TEST_CASE("sweep localization refuses a bad offset list, naming the flag", "[cli][sweep]") {
  const Outcome run = run_brainshift({"sweep", "localization", "--case", phantom_case().string(), "--offsets-mm", "0,x",
                                      "--out", (work_folder() / "localization-bad").string()},
                                     "localization-bad");
  CHECK(run.status != 0);
  CHECK(run.log.find("--offsets-mm") != std::string::npos);
}
