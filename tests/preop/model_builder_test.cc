// The whole preop chain (preop/model_builder.h) on the synthetic label scene with a
// synthetic MRA tree in the tumor hemisphere: stages, model validity, determinism of the
// bundle bytes, and the refusals of bad inputs.
#include "preop/model_builder.h"
#include "label_volumes.h"
#include "../imaging/synthetic_vessels.h"

#include "core/registration_engine.h"

#include <catch2/catch.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

using namespace brainshift;
namespace fs = std::filesystem;

namespace {

PreopImages images() {
  PreopImages im;
  im.labels = test::synthetic_labels(2.0);
  im.mri = make_volume<float>(im.labels.size, im.labels.X_ras_ijk, 0.0f);
  for (std::size_t v = 0; v < im.mri.voxels.size(); ++v) im.mri.voxels[v] = 100.0f * static_cast<float>(im.labels.voxels[v] != 0);
  // The MRA on its own finer grid, around the tumor (30, 20, 15).
  const std::array<std::int64_t, 3> size{90, 90, 90};
  const auto X = testing::grid_matrix(size, {1.0, 1.0, 1.0}, {25, 10, 5}, {0, 0, 1}, 0);
  im.mra = testing::render_intensity(testing::reference_tree({25, 10, 5}, 0.8), size, X, 20.0f, 200.0f, 5.0f, 7);
  return im;
}

Parameters coarse() {
  Parameters p;
  p.model.cell_size_mm = 8;
  p.model.tumor_cell_size_mm = 5;
  p.model.facet_distance_mm = 2;
  p.model.surface_spacing_mm = 8;
  p.model.mra_crop_margin_mm = 25;
  return p;
}

std::string bytes_of(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

}  // namespace

TEST_CASE("build_model runs every stage and gives a usable, deterministic bundle", "[preop][builder]") {
  const PreopImages im = images();
  std::vector<std::string> seen;
  BuildReport report;
  const ModelBundle a = build_model(im, coarse(), "synthetic", &report, [&](const BuildStage& s) { seen.push_back(s.name); });
  CHECK(seen == std::vector<std::string>{"check", "domain", "mesh", "surface", "conditions", "vessels", "compliance"});
  CHECK(seen == std::vector<std::string>(kBuildStageNames.begin(), kBuildStageNames.end()));
  REQUIRE(report.stages.size() == 7);
  for (const BuildStage& s : report.stages) {
    INFO(s.name << ": " << s.summary);
    CHECK(s.seconds >= 0);
    CHECK_FALSE(s.summary.empty());
  }
  const BrainModel& m = a.model;
  REQUIRE_NOTHROW(m.validate());
  CHECK(face_connected_component_count(m.mesh) == 1);
  CHECK(m.vessels.points_mm.rows() > 20);
  CHECK_FALSE(m.omega_vertices.empty());
  CHECK_FALSE(m.psi_vertices.empty());
  CHECK_FALSE(m.fixed_nodes.empty());
  CHECK(a.mri.size == im.mri.size);
  CHECK(a.mri.X_ras_ijk == im.mri.X_ras_ijk);
  CHECK(a.labels.voxels == im.labels.voxels);
  // The stored compliance fits the model: an engine takes it without recomputing.
  const RegistrationEngine stored(a.model, a.compliance);
  CHECK(stored.collision_vertex_count() == m.surface.vertices_mm.rows() + m.vessels.points_mm.rows());
  // Collision geometry on the FE mesh (issue 12): every collision vertex, surface and MRA,
  // is attached with barycentric weights in [-0.01, 1.01]; the mesh passed its gate.
  double lowest = 1, highest = 0;
  for (const BarycentricAttachment& at : stored.mapping().attachments()) {
    lowest = std::min(lowest, *std::min_element(at.weights.begin(), at.weights.end()));
    highest = std::max(highest, *std::max_element(at.weights.begin(), at.weights.end()));
  }
  CAPTURE(lowest, highest, to_string(report.mesh_gate), report.mra_points_outside_mesh);
  CHECK(lowest >= -0.01);
  CHECK(highest <= 1.01);
  // The gate's hard part holds (no ear node, one component); nodes in 3 tets may remain,
  // counted in the report (preop/mesh_gate.h).
  const MeshGateReport gate = check_mesh_gate(m.mesh, MeshGateOptions{});
  CHECK(gate.ear_nodes == 0);
  CHECK(gate.components == 1);
  CHECK(gate.thin_boundary_nodes == report.mesh_gate.thin_boundary_nodes);
  // The next seeds are meshed only while the gate fails, and the first mesh that passes is
  // kept (preop/model_builder.cc).
  const std::int64_t first_seed = coarse().model.mesh_seed;
  CAPTURE(report.mesh_seed, report.mesh_attempts);
  CHECK(report.mesh_attempts >= 1);
  CHECK(report.mesh_seed >= first_seed);
  CHECK(report.mesh_seed < first_seed + report.mesh_attempts);
  if (report.mesh_gate.passed) CHECK(report.mesh_seed == first_seed + report.mesh_attempts - 1);

  // A second build hands out the engine it factorized: the one a load of its saved bundle
  // gives (the daemon registers with it after a build, without reading the file back).
  std::shared_ptr<const RegistrationEngine> built;
  const ModelBundle b = build_model(im, coarse(), "synthetic", nullptr, {}, {}, &built);
  REQUIRE(built != nullptr);
  const fs::path dir = fs::temp_directory_path() / ("brainshift_builder_test_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  ModelBundle a_fixed = a, b_fixed = b;
  const std::string sha_a = save_model_bundle((dir / "a.bsm").string(), a_fixed);
  const std::string sha_b = save_model_bundle((dir / "b.bsm").string(), b_fixed);
  CHECK(sha_a == sha_b);
  CHECK(bytes_of(dir / "a.bsm") == bytes_of(dir / "b.bsm"));
  std::string sha_loaded;
  const ModelBundle loaded = load_model_bundle((dir / "b.bsm").string(), &sha_loaded);
  CHECK(sha_loaded == sha_b);
  const RegistrationEngine reloaded(loaded.model, loaded.compliance);
  CHECK(built->compliance().matrix() == reloaded.compliance().matrix());
  CHECK(built->model().mesh.rest_positions_mm == reloaded.model().mesh.rest_positions_mm);
  const int nodes = reloaded.model().mesh.node_count();
  CHECK((built->mapping().jacobian(nodes) - reloaded.mapping().jacobian(nodes)).norm() == 0);
  fs::remove_all(dir);
}

TEST_CASE("build_model refuses bad inputs with the reason", "[preop][builder]") {
  PreopImages im = images();
  SECTION("labels on another grid") {
    im.labels = test::synthetic_labels(3.0);
    CHECK_THROWS_WITH(build_model(im, coarse(), "x"), Catch::Contains("must share one grid"));
  }
  SECTION("no tumor") {
    for (auto& l : im.labels.voxels) if (l == LabelParameters{}.tumor) l = static_cast<std::uint16_t>(LabelParameters{}.brain);
    CHECK_THROWS_WITH(build_model(im, coarse(), "x"), Catch::Contains("no tumor voxel"));
  }
  SECTION("an MRA without vessels near the tumor") {
    for (auto& v : im.mra.voxels) v = 20.0f;
    CHECK_THROWS(build_model(im, coarse(), "x"));
  }
  SECTION("cancelled between stages") {
    int stages = 0;
    CHECK_THROWS_WITH(build_model(im, coarse(), "x", nullptr, [&](const BuildStage&) { ++stages; },
                                  [&] { return stages >= 2; }),
                      "model build cancelled");
    CHECK(stages == 2);
  }
  SECTION("an out-of-range parameter") {
    Parameters p = coarse();
    p.model.cell_size_mm = 0.1;
    CHECK_THROWS_WITH(build_model(im, p, "x"), Catch::Contains("model.cell_size_mm"));
  }
}
