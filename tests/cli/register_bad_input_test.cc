// `brainshift register` on bad input, as a user runs it: a clear error that names the
// problem, a non-zero exit status, and no output file (an output folder that already
// holds a result keeps it unchanged). One ellipsoid phantom case and its model bundle are
// made once by the binary itself, then each SECTION spoils one input.
#include "imaging/image_io.h"
#include "tests/cli/cli_fixture.h"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

using namespace brainshift::cli_testing;

std::string path_of(const std::string& name) { return (phantom_case() / name).string(); }

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> v;
  if (fs::exists(dir))
    for (const auto& e : fs::directory_iterator(dir)) v.push_back(e.path().filename());
  return v;
}

// Runs register into a folder holding one earlier result file; checks the refusal.
void check_refused(const std::vector<std::string>& inputs, const std::string& reason, const std::string& name) {
  const fs::path out = work_folder() / ("out-" + name);
  fs::create_directories(out);
  std::ofstream(out / "provenance.json") << "earlier result\n";
  std::vector<std::string> args = {"register", "--out", out.string()};
  args.insert(args.end(), inputs.begin(), inputs.end());
  const Outcome r = run_brainshift(args, name);
  INFO(r.log);
  CHECK(r.status != 0);
  CHECK_THAT(r.log, Catch::Contains(reason));
  CHECK(files_in(out) == std::vector<fs::path>{"provenance.json"});
  std::ifstream kept(out / "provenance.json");
  CHECK(std::string(std::istreambuf_iterator<char>(kept), {}) == "earlier result\n");
  // No staging folder left beside it either.
  for (const auto& e : fs::directory_iterator(work_folder()))
    CHECK(e.path().filename().string().find(".partial-") == std::string::npos);
}

}  // namespace

TEST_CASE("register refuses bad input with a clear error and writes no output", "[cli]") {
  const std::string bundle = path_of("model.bsm");
  const std::string doppler = path_of("us_doppler.nii.gz");
  const std::string bmode = path_of("us_bmode.nii.gz");
  const fs::path spoiled = work_folder() / "spoiled";
  fs::create_directories(spoiled);

  // A copy of a volume with every voxel 0, on the same grid.
  const auto zeroed = [&](const std::string& from, const std::string& name) {
    brainshift::ScalarVolume v = brainshift::read_scalar_volume(from);
    std::fill(v.voxels.begin(), v.voxels.end(), 0.0f);
    const std::string path = (spoiled / name).string();
    brainshift::write_volume(path, v);
    return path;
  };

  SECTION("an empty Doppler volume") {
    check_refused({"--bundle", bundle, "--doppler", zeroed(doppler, "empty_doppler.nii.gz"), "--bmode", bmode},
                  "Doppler volume: empty", "empty-doppler");
  }
  SECTION("an empty B-mode volume") {
    check_refused({"--bundle", bundle, "--doppler", doppler, "--bmode", zeroed(bmode, "empty_bmode.nii.gz")},
                  "B-mode volume: empty", "empty-bmode");
  }
  SECTION("no footprint found: the operator's B-mode threshold is above every face voxel") {
    check_refused({"--bundle", bundle, "--doppler", doppler, "--bmode", bmode, "--set", "intraop.bmode_threshold=100000"},
                  "no probe footprint found", "no-footprint");
  }
  SECTION("ultrasound volumes 150 mm away from the model") {
    for (const std::string& name : {std::string("doppler"), std::string("bmode")}) {
      brainshift::ScalarVolume v = brainshift::read_scalar_volume(name == "doppler" ? doppler : bmode);
      v.X_ras_ijk[3] += 150.0;  // row-major: x of the translation; the tracker put the probe beside the head
      brainshift::write_volume((spoiled / ("far_" + name + ".nii.gz")).string(), v);
    }
    check_refused({"--bundle", bundle, "--doppler", (spoiled / "far_doppler.nii.gz").string(), "--bmode",
                   (spoiled / "far_bmode.nii.gz").string()},
                  "outside the model", "far-volumes");
  }
  SECTION("a bundle of another format version") {
    const std::string other = (spoiled / "other_version.bsm").string();
    fs::copy_file(bundle, other, fs::copy_options::overwrite_existing);
    std::fstream f(other, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(16);  // the u32 format version after the 16-byte magic
    const char version[4] = {99, 0, 0, 0};
    f.write(version, 4);
    f.close();
    check_refused({"--bundle", other, "--doppler", doppler, "--bmode", bmode}, "version", "bundle-version");
  }
  SECTION("a missing bundle") {
    check_refused({"--bundle", (spoiled / "absent.bsm").string(), "--doppler", doppler, "--bmode", bmode},
                  "absent.bsm", "missing-bundle");
  }
  SECTION("a solve that does not converge (one step allowed)") {
    check_refused({"--bundle", bundle, "--doppler", doppler, "--bmode", bmode, "--set", "solver.max_steps=1"},
                  "did not converge (max_steps", "unconverged");
  }
  SECTION("an out-of-range parameter") {
    check_refused({"--bundle", bundle, "--doppler", doppler, "--bmode", bmode, "--set", "constraints.footprint_decimation_mm=-1"},
                  "constraints.footprint_decimation_mm", "bad-parameter");
  }
}

TEST_CASE("register --accept-unconverged writes the outputs of an unconverged solve, exit 3, status in provenance",
          "[cli]") {
  const fs::path out = work_folder() / "out-accepted";
  const Outcome r = run_brainshift({"register", "--bundle", path_of("model.bsm"), "--doppler", path_of("us_doppler.nii.gz"),
                                    "--bmode", path_of("us_bmode.nii.gz"), "--out", out.string(), "--set",
                                    "solver.max_steps=1", "--accept-unconverged"},
                                   "accepted");
  INFO(r.log);
  CHECK(r.status == 3);
  CHECK_THAT(r.log, Catch::Contains("did not converge"));
  REQUIRE(fs::exists(out / "displacement_field.nii"));
  std::ifstream provenance(out / "provenance.json");
  const std::string text(std::istreambuf_iterator<char>(provenance), {});
  CHECK_THAT(text, Catch::Contains("\"status\": \"max_steps\""));
  CHECK_THAT(text, Catch::Contains("\"converged\": false"));
}
