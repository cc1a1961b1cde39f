// `brainshift reconstruct` as a user runs it: a PLUS MetaImage sequence written by hand
// from the format description (reconstruction/plus_sequence.h) becomes the B-mode and
// Doppler volumes that `register` reads; bad input is refused naming the problem.
#include "tests/cli/cli_fixture.h"

#include "imaging/image_io.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace brainshift::cli_testing;

namespace {

// 20 frames of 16 x 16 pixels, 1 mm apart along +z, pixels of 0.5 mm: ImageToReference
// maps pixel (c, r) to (0.5 c, 0.5 r, f). Pixel value: 10 + f (B-mode) and a bright
// column c = 8 for the Doppler. Frame 4's transform is INVALID.
fs::path write_sequence(const std::string& name, bool doppler, const std::string& transform_name = "ImageToReference") {
  const int columns = 16, rows = 16, frames = 20;
  std::ostringstream header;
  header << "ObjectType = Image\nNDims = 3\nAnatomicalOrientation = RAI\nBinaryData = True\n"
         << "BinaryDataByteOrderMSB = False\nCompressedData = False\nDimSize = " << columns << " " << rows << " " << frames
         << "\nElementNumberOfChannels = 1\nElementSpacing = 1 1 1\nKinds = domain domain list\n"
         << "ElementType = MET_UCHAR\nUltrasoundImageOrientation = MF\nUltrasoundImageType = BRIGHTNESS\n";
  for (int f = 0; f < frames; ++f) {
    char prefix[32];
    std::snprintf(prefix, sizeof prefix, "Seq_Frame%04d_", f);
    header << prefix << transform_name << "Transform = 0.5 0 0 0 0 0.5 0 0 0 0 1 " << f << " 0 0 0 1\n";
    header << prefix << transform_name << "TransformStatus = " << (f == 4 ? "INVALID" : "OK") << "\n";
    header << prefix << "Timestamp = " << 0.1 * f << "\n" << prefix << "ImageStatus = OK\n";
  }
  header << "ElementDataFile = LOCAL\n";
  std::string pixels;
  for (int f = 0; f < frames; ++f)
    for (int r = 0; r < rows; ++r)
      for (int c = 0; c < columns; ++c) pixels += static_cast<char>(doppler ? (c == 8 ? 200 : 0) : 10 + f);
  fs::create_directories(work_folder());
  const fs::path path = work_folder() / name;
  std::ofstream(path, std::ios::binary) << header.str() << pixels;
  return path;
}

std::string text_of(const fs::path& p) {
  std::ifstream in(p);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

TEST_CASE("reconstruct turns PLUS sequences into the B-mode and Doppler volumes register reads", "[cli][reconstruct]") {
  const fs::path bmode = write_sequence("bmode.seq.mha", false), doppler = write_sequence("doppler.seq.mha", true);
  const fs::path out = work_folder() / "reconstructed";
  const Outcome r = run_brainshift({"reconstruct", "--sequence", bmode.string(), "--doppler-sequence", doppler.string(),
                                    "--out", out.string(), "--spacing-mm", "0.5"},
                                   "reconstruct");
  INFO(r.log);
  REQUIRE(r.status == 0);
  const nlohmann::json report = nlohmann::json::parse(text_of(out / "reconstruction.json"));
  CHECK(report["bmode"]["frames"] == 20);
  CHECK(report["bmode"]["frames_used"] == 19);
  CHECK(report["bmode"]["skipped_invalid_pose"] == 1);
  CHECK(report["bmode"]["sweep_length_mm"].get<double>() == Approx(19));
  const brainshift::ScalarVolume b = brainshift::read_scalar_volume((out / "us_bmode.nii.gz").string());
  const brainshift::ScalarVolume d = brainshift::read_scalar_volume((out / "us_doppler.nii.gz").string());
  CHECK(b.size == d.size);
  CHECK(b.X_ras_ijk == d.X_ras_ijk);
  // The voxel at frame 10's plane, in the middle of the image: B-mode 20 (10 + f). The
  // grid's i axis is the frames' columns (x), k their rows (y, the depth), j = k x i = -z
  // across the frames.
  const auto& X = b.X_ras_ijk;
  CAPTURE(X[3], X[7], X[11], b.size[0], b.size[1], b.size[2]);
  CHECK(X[0] == Approx(0.5));
  CHECK(X[6] == Approx(0.5));
  CHECK(X[9] == Approx(-0.5));
  const std::int64_t j = static_cast<std::int64_t>((10.0 - X[11]) / X[9] + 0.5);
  const std::int64_t k = static_cast<std::int64_t>((4.0 - X[7]) / X[6] + 0.5);
  REQUIRE(j >= 0);
  REQUIRE(j < b.size[1]);
  CHECK(b.at(8, j, k) == Approx(20));
  // The Doppler's bright column c = 8 (x = 4 mm), by its maximum.
  const std::int64_t i = static_cast<std::int64_t>((4.0 - X[3]) / X[0] + 0.5);
  CHECK(d.at(i, j, k) == Approx(200));
  CHECK(d.at(i + 4, j, k) == Approx(0));
}

TEST_CASE("reconstruct refuses a sequence without the transform asked for, and a bad matrix", "[cli][reconstruct]") {
  const fs::path probe = write_sequence("probe.seq.mha", false, "ProbeToTracker");
  const fs::path out = work_folder() / "not-reconstructed";
  Outcome r = run_brainshift({"reconstruct", "--sequence", probe.string(), "--out", out.string()}, "reconstruct-no-transform");
  CHECK(r.status == 1);
  CHECK_THAT(r.log, Catch::Contains("ImageToReference") && Catch::Contains("ProbeToTracker"));
  CHECK_FALSE(fs::exists(out / "us_bmode.nii.gz"));
  // Named, and composed with an ImageToProbe calibration, it goes through.
  r = run_brainshift({"reconstruct", "--sequence", probe.string(), "--out", out.string(), "--transform", "ProbeToTracker",
                      "--image-to-probe", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"},
                     "reconstruct-probe");
  INFO(r.log);
  CHECK(r.status == 0);
  r = run_brainshift({"reconstruct", "--sequence", probe.string(), "--out", out.string(), "--transform", "ProbeToTracker",
                      "--image-to-probe", "1 0 0"},
                     "reconstruct-bad-matrix");
  CHECK(r.status == 1);
  CHECK_THAT(r.log, Catch::Contains("--image-to-probe needs 16 numbers"));
}
