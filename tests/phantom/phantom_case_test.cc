#include "preop/phantom/phantom_case.h"

#include "imaging/image_io.h"
#include "preop/case_manifest.h"
#include "reconstruction/plus_sequence.h"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>

namespace brainshift {
namespace {

namespace fs = std::filesystem;

PhantomCaseOptions fast_options(std::uint64_t seed) {
  PhantomCaseOptions o;
  o.kind = PhantomKind::kEllipsoid;
  o.seed = seed;
  o.mesh_spacing_mm = 5;  // coarser than the command's default, for speed
  o.ultrasound.voxel_mm = 0.5;
  return o;
}

std::string file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

fs::path fresh_folder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("brainshift_phantom_test_" + name);
  fs::remove_all(dir);
  return dir;
}

}  // namespace

TEST_CASE("phantom case folder: manifest roles, frames, units and keys", "[case]") {
  const PhantomCase c = generate_phantom_case(fast_options(1));
  const fs::path dir = fresh_folder("manifest");
  const std::string manifest_path = write_phantom_case(c, dir.string());
  std::ifstream in(manifest_path);
  const nlohmann::json j = nlohmann::json::parse(in);
  CHECK(j["case_id"] == "ellipsoid-s1");
  // The truth's family and parameters are recorded.
  CHECK(j["truth"]["family"] == "fe");
  CHECK(j["truth"]["parameters"]["brain_youngs_n_per_mm2"].get<double>() > 0);
  CHECK(j["truth"]["max_displacement_gradient"].get<double>() > 0);
  std::set<std::string> roles;
  for (const auto& f : j["files"]) {
    roles.insert(f["role"].get<std::string>());
    CHECK(f["frame"] == "RAS");
    CHECK(f.contains("units"));
    REQUIRE(fs::exists(dir / f["path"].get<std::string>()));
  }
  for (const char* role : {"mri", "labels", "mra", "doppler", "bmode", "true_displacement", "landmarks", "vessel_tree",
                           "craniotomy"}) {
    CAPTURE(role);
    CHECK(roles.count(role) == 1);
  }
  // The vector file states the frame of its components; read in that frame it is the
  // field in memory (RAS), read in the other one x and y flip.
  const CaseManifest manifest = read_case_manifest(dir.string());
  // The folder's own name, however the folder is written (the sweeps name their rows by it).
  CHECK(manifest.folder_name == "brainshift_phantom_test_manifest");
  CHECK(read_case_manifest(dir.string() + "/").folder_name == manifest.folder_name);
  CHECK(read_case_manifest((dir / ".").string()).folder_name == manifest.folder_name);
  REQUIRE(manifest.component_frame("true_displacement") == "LPS");
  CHECK_THROWS_WITH(manifest.component_frame("mri"), Catch::Contains("role 'mri' states no \"component_frame\""));
  const VectorVolume truth = read_vector_volume(manifest.path("true_displacement"),
                                                parse_component_frame(manifest.component_frame("true_displacement"), "test"));
  const VectorVolume flipped = read_vector_volume(manifest.path("true_displacement"), ComponentFrame::kRas);
  REQUIRE(truth.voxels.size() == c.true_displacement.voxels.size());
  double largest = 0, round_trip = 0, flip = 0;
  for (std::size_t n = 0; n < truth.voxels.size(); ++n) {
    for (int a = 0; a < 3; ++a) {
      round_trip = std::max(round_trip, std::abs(static_cast<double>(truth.voxels[n][a] - c.true_displacement.voxels[n][a])));
    }
    flip = std::max(flip, std::abs(static_cast<double>(flipped.voxels[n][0] + truth.voxels[n][0])) +
                              std::abs(static_cast<double>(flipped.voxels[n][2] - truth.voxels[n][2])));
    largest = std::max(largest, std::abs(static_cast<double>(truth.voxels[n][0])));
  }
  CHECK(largest > 0.1);  // the field moves along x somewhere: the flip is visible
  CHECK(round_trip < 1e-5);
  CHECK(flip < 1e-5);
  for (const char* key : {"initial_vessel_mm", "initial_tumor_mm", "best_rigid_vessel_mm", "best_rigid_tumor_mm", "max_shift_mm"}) {
    CAPTURE(key);
    REQUIRE(j.contains(key));
    CHECK(j[key].get<double>() > 0);
  }
  // Landmarks before/after pair up, and their mean distances are the manifest's.
  std::ifstream lin(dir / "landmarks.json");
  const nlohmann::json l = nlohmann::json::parse(lin);
  CHECK(l["frame"] == "RAS");
  for (const char* group : {"vessel", "tumor", "structure"}) {
    CAPTURE(group);
    REQUIRE(l[group]["before"].size() == l[group]["after"].size());
    CHECK(l[group]["before"].size() > 3);
  }
  double sum = 0;
  for (std::size_t n = 0; n < l["tumor"]["before"].size(); ++n) {
    double d2 = 0;
    for (int a = 0; a < 3; ++a) {
      const double d = l["tumor"]["after"][n][a].get<double>() - l["tumor"]["before"][n][a].get<double>();
      d2 += d * d;
    }
    sum += std::sqrt(d2);
  }
  CHECK(sum / l["tumor"]["before"].size() == Approx(j["initial_tumor_mm"].get<double>()));
  std::ifstream tin(dir / "vessel_tree.json");
  const nlohmann::json t = nlohmann::json::parse(tin);
  CHECK(t["points_before"].size() == t["points_after"].size());
  CHECK(t["radii_mm"].size() == t["points_before"].size());
  CHECK(t["edges"].size() > 100);
  fs::remove_all(dir);
}

TEST_CASE("phantom case: the same arguments give the same files", "[case]") {
  const fs::path a = fresh_folder("a"), b = fresh_folder("b");
  write_phantom_case(generate_phantom_case(fast_options(2)), a.string());
  write_phantom_case(generate_phantom_case(fast_options(2)), b.string());
  int files = 0;
  for (const auto& entry : fs::directory_iterator(a)) {
    CAPTURE(entry.path().filename().string());
    REQUIRE(fs::exists(b / entry.path().filename()));
    CHECK(file_bytes(entry.path()) == file_bytes(b / entry.path().filename()));
    ++files;
  }
  CHECK(files >= 10);
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST_CASE("phantom case with a 2D sweep: PLUS sequences, their roles, the sweep key, the rest unchanged", "[case][sweep]") {
  PhantomCaseOptions options = fast_options(1);
  options.sweep = SweepKind::k2d;
  const PhantomCase c = generate_phantom_case(options);
  REQUIRE(c.sweep);
  const FreehandSweep& sweep = *c.sweep;
  const fs::path dir = fresh_folder("sweep"), plain = fresh_folder("plain");
  std::ifstream in(write_phantom_case(c, dir.string()));
  const nlohmann::json j = nlohmann::json::parse(in);
  write_phantom_case(generate_phantom_case(fast_options(1)), plain.string());

  // The sequences read back as the frames in memory, with their poses and statuses.
  const CaseManifest manifest = read_case_manifest(dir.string());
  const nlohmann::json& s = j["sweep"];
  REQUIRE(s["transform"] == "ProbeToReference");
  PlusSequenceOptions read_options;
  read_options.transform = s["transform"].get<std::string>();
  for (const auto& [role, frames] : {std::pair{"sweep_bmode", &sweep.bmode}, std::pair{"sweep_doppler", &sweep.doppler}}) {
    CAPTURE(role);
    const PlusSequence sequence = read_plus_sequence(manifest.path(role), read_options);
    REQUIRE(sequence.frames.size() == frames->size());
    CHECK(sequence.image_orientation == "MF");
    for (std::size_t f = 0; f < frames->size(); ++f) {
      CAPTURE(f);
      CHECK(sequence.frames[f].pixels == (*frames)[f].pixels);
      CHECK(sequence.frames[f].timestamp_s == (*frames)[f].timestamp_s);
      CHECK(sequence.frames[f].pose_valid == sweep.probe_to_reference[f].valid);
      CHECK(sequence.frames[f].image_to_reference_mm == sweep.probe_to_reference[f].matrix);
    }
  }
  for (const auto& f : j["files"]) {
    if (f["role"].get<std::string>().starts_with("sweep_")) CHECK(f["frame"] == "Reference");
  }
  CHECK(s["image_to_probe"].get<Matrix4Rows>() == sweep.image_to_probe);
  CHECK(s["reference_to_ras"].get<Matrix4Rows>() == sweep.reference_to_ras);
  CHECK(s["frames"] == sweep.bmode.size());
  CHECK(s["dropped_frames"] == sweep.dropped_frames);
  CHECK(s["spacing_mm"] == options.ultrasound.voxel_mm);
  CHECK(s["frame_rate_hz"] == options.freehand.frame_rate_hz);
  CHECK(s["tremor"]["translation_mm"] == options.freehand.tremor_translation_mm);

  // Every other file is the one the case without the sweep has.
  int compared = 0;
  for (const auto& entry : fs::directory_iterator(plain)) {
    const std::string name = entry.path().filename().string();
    if (name == "case.json") continue;
    CAPTURE(name);
    CHECK(file_bytes(entry.path()) == file_bytes(dir / name));
    ++compared;
  }
  CHECK(compared >= 9);
  fs::remove_all(dir);
  fs::remove_all(plain);
}

TEST_CASE("sweep kinds parse and unknown ones are refused", "[case]") {
  CHECK(parse_sweep_kind("none") == SweepKind::kNone);
  CHECK(to_string(parse_sweep_kind("2d")) == "2d");
  CHECK_THROWS_WITH(parse_sweep_kind("3d"), Catch::Contains("'3d'"));
}

TEST_CASE("phantom kinds parse and unknown ones are refused", "[case]") {
  CHECK(parse_phantom_kind("colin27") == PhantomKind::kColin27);
  CHECK(to_string(parse_phantom_kind("ellipsoid")) == "ellipsoid");
  CHECK_THROWS_WITH(parse_phantom_kind("sphere"), Catch::Contains("sphere"));
}

}  // namespace brainshift
