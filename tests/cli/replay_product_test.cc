// The product's own pipeline through the daemon (`brainshift replay --offline` runs the
// daemon's service in process), on the ellipsoid phantom's console session: a converged
// registration ends Done with its field; one that cannot converge ends Failed with
// NotConverged, and no field is sent as if it were a result.
#include "tests/cli/cli_fixture.h"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace fs = std::filesystem;
using namespace brainshift::cli_testing;

namespace {

// The one register job folder of a replay output.
fs::path register_job(const fs::path& out) {
  fs::path found;
  for (const auto& e : fs::directory_iterator(out)) {
    if (e.is_directory() && e.path().filename().string().find("_register_") != std::string::npos) found = e.path();
  }
  REQUIRE_FALSE(found.empty());
  return found;
}

std::string text_of(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

const fs::path& recording() {
  static const fs::path path = [] {
    const fs::path p = work_folder() / "ellipsoid-session.igtlrec";
    const Outcome r = run_brainshift({"session", "--case", phantom_case().string(), "--out", p.string()}, "session");
    INFO(r.log);
    REQUIRE(r.status == 0);
    return p;
  }();
  return path;
}

}  // namespace

TEST_CASE("the product pipeline through the daemon: a converged registration ends Done with its field", "[cli][replay]") {
  const fs::path out = work_folder() / "replay-converged";
  const Outcome r = run_brainshift({"replay", recording().string(), "--offline", "--out", out.string()}, "replay-converged");
  INFO(r.log);
  CHECK(r.status == 0);
  const fs::path job = register_job(out);
  CHECK_THAT(text_of(job / "job.json"), Catch::Contains("\"Done\""));
  CHECK(fs::exists(job / "DISPLACEMENT.igtl"));
  CHECK_THAT(r.log, Catch::Contains("biomechanical converged"));
}

TEST_CASE("the product pipeline through the daemon: an unconverged solve fails the job, no field sent", "[cli][replay]") {
  const fs::path out = work_folder() / "replay-unconverged";
  const Outcome r = run_brainshift(
      {"replay", recording().string(), "--offline", "--out", out.string(), "--set", "solver.max_steps=1"},
      "replay-unconverged");
  INFO(r.log);
  CHECK(r.status == 3);  // replay: a job did not end Done
  CHECK_THAT(r.log, Catch::Contains("NotConverged"));
  CHECK_THAT(r.log, Catch::Contains("did not converge (max_steps"));
  const fs::path job = register_job(out);
  CHECK_THAT(text_of(job / "job.json"), Catch::Contains("\"Failed\""));
  CHECK_FALSE(fs::exists(job / "DISPLACEMENT.igtl"));
  CHECK_FALSE(fs::exists(job / "WARPED_MRI.igtl"));
}
