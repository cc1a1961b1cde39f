// The product's own pipeline through the daemon (`brainshift replay --offline` runs the
// daemon's service in process), on the ellipsoid phantom's console session: a converged
// registration ends Done with its field; one that cannot converge ends Failed with
// NotConverged, and no field is sent as if it were a result; a freehand 2D sweep streamed
// as PlusServer would is reconstructed and registered.
#include "tests/cli/cli_fixture.h"

#include <catch2/catch.hpp>

#include <nlohmann/json.hpp>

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

TEST_CASE("a freehand 2D sweep through the daemon: streamed, reconstructed, registered, and it corrects the shift",
          "[cli][replay][sweep]") {
  const fs::path case_dir = work_folder() / "ellipsoid-sweep";
  Outcome r = run_brainshift({"phantom", "ellipsoid", "--seed", "1", "--sweep", "2d", "--out", case_dir.string()}, "phantom-sweep");
  INFO(r.log);
  REQUIRE(r.status == 0);
  const fs::path session = work_folder() / "ellipsoid-sweep.igtlrec";
  r = run_brainshift({"session", "--case", case_dir.string(), "--sweep", "2d", "--out", session.string()}, "session-sweep");
  REQUIRE(r.status == 0);
  const fs::path out = work_folder() / "replay-sweep";
  r = run_brainshift({"replay", session.string(), "--offline", "--out", out.string()}, "replay-sweep");
  CHECK(r.status == 0);
  CHECK_THAT(r.log, Catch::Contains("biomechanical converged"));
  const fs::path job = register_job(out);
  const std::string status = text_of(job / "job.json");
  CHECK_THAT(status, Catch::Contains("\"Done\"") && Catch::Contains("\"reconstruction\"") &&
                         Catch::Contains("\"reference_to_ras\": \"TRANSFORM ReferenceToRas\""));
  CHECK(fs::exists(job / "RECON_BMODE.igtl"));
  CHECK(fs::exists(job / "RECON_DOPPLER.igtl"));
  // The field of the reconstructed acquisition, scored against the phantom's truth.
  r = run_brainshift({"evaluate", "--case", case_dir.string(), "--field", (job / "DISPLACEMENT.igtl").string(), "--json"},
                     "evaluate-sweep");
  REQUIRE(r.status == 0);
  const auto begin = r.log.find('{'), end = r.log.rfind('}');  // spdlog lines around the JSON
  REQUIRE(begin != std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(r.log.substr(begin, end - begin + 1));
  INFO(j.dump(2));
  CHECK(j["tumor_after_mm"].get<double>() < 0.5 * j["tumor_before_mm"].get<double>());
  CHECK(j["vessel_after_mm"].get<double>() < 0.75 * j["vessel_before_mm"].get<double>());
}
