#include "preop/model_bundle.h"

#include "core/synthetic_scene.h"

#include <catch2/catch.hpp>

#include "core/version.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>

using namespace brainshift;

namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  const fs::path d = fs::temp_directory_path() / ("brainshift_bundle_test_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

// A small bundle from the procedural scene (12 mm grid), its compliance computed.
const ModelBundle& reference_bundle() {
  static const ModelBundle b = [] {
    SyntheticSceneOptions o;
    o.fe_spacing_mm = 12;
    o.surface_spacing_mm = 12;
    ModelBundle bundle;
    bundle.case_id = "scene";
    bundle.model = make_synthetic_scene(o, bundle.parameters.material).model;
    bundle.vessel_radii_mm.assign(bundle.model.vessels.points_mm.rows(), 1.25);
    bundle.compliance = RegistrationEngine(bundle.model).compliance();
    const std::array<double, 16> X{-1, 0, 0, 5, 0, -1, 0, 6, 0, 0, 1.5, 7, 0, 0, 0, 1};
    bundle.mri = make_volume<float>({10, 20, 30}, X, 0.0f);
    for (std::size_t v = 0; v < bundle.mri.voxels.size(); ++v) bundle.mri.voxels[v] = 0.25f * static_cast<float>(v % 97);
    bundle.labels = make_volume<std::uint16_t>({10, 20, 30}, X, 0);
    for (std::size_t v = 0; v < bundle.labels.voxels.size(); ++v) bundle.labels.voxels[v] = static_cast<std::uint16_t>(v % 7);
    bundle.input_sha256["mri"] = "00ff";
    bundle.parameters.model.cell_size_mm = 7;
    return bundle;
  }();
  return b;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const fs::path& p, const std::string& bytes) { std::ofstream(p, std::ios::binary) << bytes; }

}  // namespace

TEST_CASE("a bundle round trip gives back every part bit for bit", "[bundle]") {
  const fs::path path = temp_dir() / "roundtrip.bsm";
  const ModelBundle& a = reference_bundle();
  const std::string saved_sha = save_model_bundle(path.string(), a);
  std::string loaded_sha;
  const ModelBundle b = load_model_bundle(path.string(), &loaded_sha);
  CHECK(saved_sha == loaded_sha);
  CHECK(saved_sha.size() == 64);
  CHECK(b.case_id == a.case_id);
  CHECK(to_yaml(b.parameters) == to_yaml(a.parameters));
  CHECK(b.model.mesh.rest_positions_mm == a.model.mesh.rest_positions_mm);
  CHECK(b.model.mesh.tets == a.model.mesh.tets);
  CHECK(b.model.mesh.labels == a.model.mesh.labels);
  CHECK(b.model.surface.vertices_mm == a.model.surface.vertices_mm);
  CHECK(b.model.surface.triangles == a.model.surface.triangles);
  CHECK(b.model.vessels.points_mm == a.model.vessels.points_mm);
  CHECK(b.model.vessels.edges == a.model.vessels.edges);
  CHECK(b.vessel_radii_mm == a.vessel_radii_mm);
  CHECK(b.model.omega_vertices == a.model.omega_vertices);
  CHECK(b.model.psi_vertices == a.model.psi_vertices);
  CHECK(b.model.fixed_nodes == a.model.fixed_nodes);
  CHECK(b.compliance.matrix() == a.compliance.matrix());
  CHECK(b.mri.size == a.mri.size);
  CHECK(b.mri.X_ras_ijk == a.mri.X_ras_ijk);
  CHECK(b.mri.voxels == a.mri.voxels);
  CHECK(b.labels.voxels == a.labels.voxels);
  CHECK(b.labels.X_ras_ijk == a.labels.X_ras_ijk);
  CHECK(b.input_sha256 == a.input_sha256);
  CHECK(b.software_version == std::string(software_version()));
  // Materials are rebuilt from the stored parameters.
  REQUIRE(b.model.mesh.materials.size() == a.model.mesh.materials.size());
  // The same bundle saved twice has the same bytes (no timestamps).
  const fs::path again = temp_dir() / "again.bsm";
  save_model_bundle(again.string(), a);
  CHECK(read_bytes(path) == read_bytes(again));
  // An engine built from the stored compliance solves like one that computed it.
  SyntheticSceneOptions o;
  o.fe_spacing_mm = 12;
  o.surface_spacing_mm = 12;
  const IntraopTargets targets = make_synthetic_scene(o, MaterialParameters{}).targets;
  const RegistrationEngine computed(a.model);
  const RegistrationEngine stored(b.model, b.compliance);
  const Parameters p;
  CHECK(stored.solve(targets, p).node_positions_mm == computed.solve(targets, p).node_positions_mm);
}

TEST_CASE("damaged, truncated, foreign and future bundles are refused with the reason", "[bundle]") {
  const fs::path dir = temp_dir();
  const fs::path good = dir / "good.bsm";
  save_model_bundle(good.string(), reference_bundle());
  const std::string bytes = read_bytes(good);

  write_bytes(dir / "truncated.bsm", bytes.substr(0, bytes.size() / 2));
  CHECK_THROWS_WITH(load_model_bundle((dir / "truncated.bsm").string()), Catch::Contains("truncated"));
  write_bytes(dir / "short.bsm", bytes.substr(0, 10));
  CHECK_THROWS_WITH(load_model_bundle((dir / "short.bsm").string()), Catch::Contains("too short"));

  std::string flipped = bytes;
  flipped[bytes.size() - 100] ^= 0x01;  // inside the compliance section
  write_bytes(dir / "flipped.bsm", flipped);
  CHECK_THROWS_WITH(load_model_bundle((dir / "flipped.bsm").string()), Catch::Contains("checksum"));

  std::string future = bytes;
  future[16] = 2;  // format version field
  write_bytes(dir / "future.bsm", future);
  CHECK_THROWS_WITH(load_model_bundle((dir / "future.bsm").string()), Catch::Contains("format version 2"));

  write_bytes(dir / "foreign.bsm", std::string(100, 'x'));
  CHECK_THROWS_WITH(load_model_bundle((dir / "foreign.bsm").string()), Catch::Contains("not a brainshift model bundle"));
  CHECK_THROWS_WITH(load_model_bundle((dir / "missing.bsm").string()), Catch::Contains("cannot open"));
}

TEST_CASE("a save never goes through a half-written target", "[bundle]") {
  const fs::path dir = temp_dir();
  const fs::path path = dir / "atomic.bsm";
  const std::string sha = save_model_bundle(path.string(), reference_bundle());
  // A save killed mid-write leaves only its temporary file; the bundle is untouched.
  write_bytes(dir / "atomic.bsm.partial-99999", "half a bundle");
  std::string loaded;
  load_model_bundle(path.string(), &loaded);
  CHECK(loaded == sha);
  // A save that cannot write leaves nothing behind and says where it failed.
  CHECK_THROWS_WITH(save_model_bundle((dir / "no_such_dir" / "x.bsm").string(), reference_bundle()),
                    Catch::Contains("cannot create model bundle"));
  // Saving over the bundle replaces it whole and leaves no temporary file of its own.
  CHECK(save_model_bundle(path.string(), reference_bundle()) == sha);
  int own_temporaries = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    own_temporaries += entry.path().filename().string() == "atomic.bsm.partial-" + std::to_string(::getpid());
  }
  CHECK(own_temporaries == 0);
}
