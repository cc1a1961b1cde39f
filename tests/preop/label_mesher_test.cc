#include "preop/label_mesher.h"
#include "preop/model_domain.h"
#include "label_volumes.h"

#include "core/mesh_quality.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <iostream>

using namespace brainshift;

namespace {

const ModelDomain& domain() {
  static const ModelDomain d = select_model_domain(test::synthetic_labels(2.0), LabelParameters{});
  return d;
}

LabelMeshingOptions options() {
  LabelMeshingOptions o;
  o.cell_size_mm = 8;
  o.facet_size_mm = 8;
  o.facet_distance_mm = 2;
  o.fine_cell_size_mm = 4;
  o.fine_subdomain = static_cast<int>(ModelSubdomain::kTumor);
  return o;
}

}  // namespace

TEST_CASE("model domain keeps the tumor hemisphere and drops cerebellum, falx and tentorium", "[preop]") {
  const ModelDomain& d = domain();
  REQUIRE(d.tumor_voxels > 0);
  REQUIRE(d.brain_voxels > 0);
  REQUIRE(d.brainstem_voxels > 0);
  // The falx of the scene is the plane x = 0 and the tumor is at x = +30.
  CHECK(std::abs(d.falx_plane.normal.x()) == Approx(1.0).margin(1e-6));
  CHECK(d.falx_plane.normal.x() > 0);
  CHECK(std::abs(d.falx_plane.point_ras_mm.x()) < 1e-6);
  for (std::int64_t k = 0; k < d.subdomains.size[2]; ++k)
    for (std::int64_t j = 0; j < d.subdomains.size[1]; ++j)
      for (std::int64_t i = 0; i < d.subdomains.size[0]; ++i) {
        if (d.subdomains.at(i, j, k) == 0) continue;
        const auto p = d.subdomains.ras_of_index(double(i), double(j), double(k));
        REQUIRE(p[0] > 0);                       // tumor side only
        REQUIRE_FALSE((p[1] < -20 && p[2] < -15 && std::hypot(p[0], p[1] + 5) >= 10));  // no cerebellum
      }
}

TEST_CASE("every missing label is refused with its name", "[preop]") {
  const LabelParameters n;
  for (const auto& [name, number] : std::vector<std::pair<std::string, int>>{
           {"tumor", n.tumor}, {"falx", n.falx}, {"tentorium", n.tentorium}, {"brainstem", n.brainstem},
           {"brain", n.brain}}) {
    LabelVolume v = test::synthetic_labels(4.0);
    for (auto& l : v.voxels) if (l == number) l = 0;
    CAPTURE(name);
    REQUIRE_THROWS_WITH(select_model_domain(v, n), Catch::Contains("no " + name + " voxel"));
  }
}

TEST_CASE("CGAL mesh of the label volume is valid, connected and finer in the tumor", "[preop]") {
  const LabelMesh m = mesh_label_volume(domain().subdomains, options());
  std::cout << "synthetic hemisphere: " << to_string(mesh_quality(m.mesh)) << ", removed " << m.removed_tets << " tets\n";
  TetMesh mesh = m.mesh;
  mesh.labels.assign(mesh.tet_count(), TissueLabel::kBrain);
  mesh.materials.assign(mesh.tet_count(), Material{});
  REQUIRE_NOTHROW(mesh.validate());
  CHECK(face_connected_component_count(mesh) == 1);
  const MeshQuality q = mesh_quality(mesh);
  CHECK(q.min_dihedral_deg > 1.0);  // exuded: no flat slivers
  REQUIRE(m.subdomains.size() == static_cast<std::size_t>(mesh.tet_count()));
  // Tumor tets are smaller: compare mean volumes.
  double tumor_volume = 0, brain_volume = 0;
  int tumor_tets = 0, brain_tets = 0;
  for (int t = 0; t < mesh.tet_count(); ++t) {
    const double v = mesh.signed_volume(t, mesh.rest_positions_mm);
    if (m.subdomains[t] == static_cast<std::uint8_t>(ModelSubdomain::kTumor)) { tumor_volume += v; ++tumor_tets; }
    if (m.subdomains[t] == static_cast<std::uint8_t>(ModelSubdomain::kBrain)) { brain_volume += v; ++brain_tets; }
  }
  REQUIRE(tumor_tets > 0);
  REQUIRE(brain_tets > 0);
  CHECK(tumor_volume / tumor_tets < 0.5 * brain_volume / brain_tets);
  // Tumor volume close to the sphere's 4/3 pi 12^3 = 7238 mm^3 (voxelised at 2 mm).
  CHECK(tumor_volume == Approx(7238).epsilon(0.2));
}

TEST_CASE("meshing is deterministic and independent of the index-axis handedness", "[preop]") {
  const LabelMesh a = mesh_label_volume(domain().subdomains, options());
  const LabelMesh b = mesh_label_volume(domain().subdomains, options());
  REQUIRE(a.mesh.node_count() == b.mesh.node_count());
  CHECK(a.mesh.rest_positions_mm == b.mesh.rest_positions_mm);
  CHECK(a.mesh.tets == b.mesh.tets);
  // A flipped, rotated grid: all tets still positive in RAS.
  const ModelDomain oblique = select_model_domain(test::synthetic_labels(2.0, {}, true), LabelParameters{});
  TetMesh m = mesh_label_volume(oblique.subdomains, options()).mesh;
  m.labels.assign(m.tet_count(), TissueLabel::kBrain);
  m.materials.assign(m.tet_count(), Material{});
  REQUIRE_NOTHROW(m.validate());
}

TEST_CASE("pieces detached from the hemisphere are dropped from the model domain", "[preop]") {
  const LabelParameters n;
  LabelVolume v = test::synthetic_labels(2.0);
  // A blob of brain outside the ellipsoidal brain (x > 60 mm), on the tumor's side.
  std::int64_t blob = 0;
  for (std::int64_t k = 0; k < v.size[2]; ++k)
    for (std::int64_t j = 0; j < v.size[1]; ++j)
      for (std::int64_t i = 0; i < v.size[0]; ++i) {
        const auto p = v.ras_of_index(double(i), double(j), double(k));
        if (p[0] > 65 && p[0] < 71 && std::abs(p[1]) < 3 && std::abs(p[2]) < 3) {
          v.at(i, j, k) = static_cast<std::uint16_t>(n.brain);
          ++blob;
        }
      }
  REQUIRE(blob > 0);
  const ModelDomain d = select_model_domain(v, n);
  CHECK(d.islands == domain().islands + 1);
  CHECK(d.island_voxels == domain().island_voxels + blob);
  CHECK(d.brain_voxels == domain().brain_voxels);
  for (std::int64_t k = 0; k < d.subdomains.size[2]; ++k)
    for (std::int64_t j = 0; j < d.subdomains.size[1]; ++j)
      for (std::int64_t i = 0; i < d.subdomains.size[0]; ++i) {
        if (d.subdomains.at(i, j, k) == 0) continue;
        REQUIRE(d.subdomains.ras_of_index(double(i), double(j), double(k))[0] < 62);
      }
}
