// Collision surface and automatic boundary conditions (§5.1.3) on the synthetic label
// scene of label_volumes.h: falx at x = 0 above z = -10, tentorium shelf at z = -15 for
// y < -20, brainstem column around (0, -5) below z = -12, tumor hemisphere x > 0.
#include "preop/boundary_conditions.h"
#include "preop/collision_surface.h"
#include "preop/label_mesher.h"
#include "preop/model_domain.h"
#include "label_volumes.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <iostream>
#include <map>
#include <set>

using namespace brainshift;

namespace {

struct Scene {
  ModelDomain domain;
  TetMesh mesh;
  std::vector<bool> brainstem;
  SurfaceMesh surface;
};

const Scene& scene() {
  static const Scene s = [] {
    Scene r;
    r.domain = select_model_domain(test::synthetic_labels(2.0), LabelParameters{});
    LabelMeshingOptions o;
    o.cell_size_mm = o.facet_size_mm = 6;
    o.facet_distance_mm = 1.5;
    LabelMesh m = mesh_label_volume(r.domain.subdomains, o);
    r.mesh = m.mesh;
    r.mesh.labels.assign(r.mesh.tet_count(), TissueLabel::kBrain);
    r.mesh.materials.assign(r.mesh.tet_count(), Material{});
    for (auto code : m.subdomains) r.brainstem.push_back(code == static_cast<std::uint8_t>(ModelSubdomain::kBrainstem));
    r.surface = make_collision_surface(r.mesh, 8.0);
    return r;
  }();
  return s;
}

double enclosed_volume_mm3(const SurfaceMesh& s) {
  double v = 0;
  for (int f = 0; f < s.triangles.rows(); ++f) {
    const Eigen::Vector3d a = s.vertices_mm.row(s.triangles(f, 0)), b = s.vertices_mm.row(s.triangles(f, 1)),
                          c = s.vertices_mm.row(s.triangles(f, 2));
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

double mesh_volume_mm3(const TetMesh& m) {
  double v = 0;
  for (int t = 0; t < m.tet_count(); ++t) v += m.signed_volume(t, m.rest_positions_mm);
  return v;
}

}  // namespace

TEST_CASE("collision surface is closed, outward, coarser than the mesh boundary and keeps the volume", "[preop]") {
  const Scene& s = scene();
  REQUIRE_NOTHROW(s.surface.validate());
  // Closed 2-manifold: every undirected edge in exactly two triangles, once each way.
  std::map<std::pair<int, int>, int> directed;
  for (int f = 0; f < s.surface.triangles.rows(); ++f)
    for (int e = 0; e < 3; ++e) ++directed[{s.surface.triangles(f, e), s.surface.triangles(f, (e + 1) % 3)}];
  for (const auto& [edge, count] : directed) {
    REQUIRE(count == 1);
    REQUIRE(directed.count({edge.second, edge.first}) == 1);
  }
  const double vs = enclosed_volume_mm3(s.surface), vm = mesh_volume_mm3(s.mesh);
  std::cout << "collision surface: " << s.surface.vertices_mm.rows() << " vertices (mesh boundary "
            << boundary_faces(s.mesh).rows() << " faces), mean edge " << mean_edge_length_mm(s.surface)
            << " mm, volume " << vs / vm << " of the mesh's\n";
  CHECK(vs > 0);  // outward orientation
  CHECK(vs == Approx(vm).epsilon(0.05));
  CHECK(s.surface.triangles.rows() < boundary_faces(s.mesh).rows());
  CHECK(mean_edge_length_mm(s.surface) > 5.0);
}

TEST_CASE("Omega, Psi and fixed sets are non-empty, disjoint and where they belong", "[preop]") {
  const Scene& s = scene();
  ModelParameters p;
  p.omega_distance_mm = 4;
  p.fixed_base_height_mm = 6;
  const BoundaryConditions bc =
      choose_boundary_conditions(s.mesh, s.brainstem, s.surface, s.domain.falx_points_mm, s.domain.tentorium_points_mm, p);
  REQUIRE_FALSE(bc.omega_vertices.empty());
  REQUIRE_FALSE(bc.psi_vertices.empty());
  REQUIRE_FALSE(bc.fixed_nodes.empty());
  std::vector<int> both;
  std::set_intersection(bc.omega_vertices.begin(), bc.omega_vertices.end(), bc.psi_vertices.begin(),
                        bc.psi_vertices.end(), std::back_inserter(both));
  CHECK(both.empty());
  CHECK(bc.omega_vertices.size() + bc.psi_vertices.size() == static_cast<std::size_t>(s.surface.vertices_mm.rows()));
  // Omega lies on the medial (falx) face or on the tentorium shelf.
  for (int v : bc.omega_vertices) {
    const Eigen::Vector3d q = s.surface.vertices_mm.row(v);
    const bool near_falx = q.x() < 1.0 + p.omega_distance_mm + 2.0 && q.z() > -10 - p.omega_distance_mm - 2.0;
    const bool near_tentorium = q.y() < -20 + p.omega_distance_mm + 2.0 && std::abs(q.z() + 15) < p.omega_distance_mm + 3.0;
    CAPTURE(q.transpose());
    CHECK((near_falx || near_tentorium));
  }
  // The lateral convexity (x > 40 mm) away from the tentorium shelf (y < -20) is all Psi.
  for (int v = 0; v < s.surface.vertices_mm.rows(); ++v)
    if (s.surface.vertices_mm(v, 0) > 40 && s.surface.vertices_mm(v, 1) > -15) CHECK(std::binary_search(bc.psi_vertices.begin(), bc.psi_vertices.end(), v));
  // Fixed nodes are brainstem nodes at its base.
  double lowest = 1e9;
  for (int t = 0; t < s.mesh.tet_count(); ++t)
    if (s.brainstem[t])
      for (int c = 0; c < 4; ++c) lowest = std::min(lowest, s.mesh.rest_positions_mm(s.mesh.tets(t, c), 2));
  for (int n : bc.fixed_nodes) {
    const Eigen::Vector3d q = s.mesh.rest_positions_mm.row(n);
    CHECK(q.z() <= lowest + p.fixed_base_height_mm + 1e-9);
    CHECK(std::hypot(q.x(), q.y() + 5) < 10 + 3);
  }
}

TEST_CASE("boundary conditions refuse impossible settings with the parameter's name", "[preop]") {
  const Scene& s = scene();
  ModelParameters p;
  p.omega_distance_mm = 1e-3;  // below the distance of any vertex to a voxel centre
  CHECK_THROWS_WITH(choose_boundary_conditions(s.mesh, s.brainstem, s.surface, s.domain.falx_points_mm,
                                               s.domain.tentorium_points_mm, p),
                    Catch::Contains("model.omega_distance_mm"));
  p.omega_distance_mm = 500;  // everything would be Omega: no Psi left
  CHECK_THROWS_WITH(choose_boundary_conditions(s.mesh, s.brainstem, s.surface, s.domain.falx_points_mm,
                                               s.domain.tentorium_points_mm, p),
                    Catch::Contains("model.omega_distance_mm"));
  const std::vector<bool> no_brainstem(s.brainstem.size(), false);
  CHECK_THROWS_WITH(choose_boundary_conditions(s.mesh, no_brainstem, s.surface, s.domain.falx_points_mm,
                                               s.domain.tentorium_points_mm, ModelParameters{}),
                    Catch::Contains("no brainstem tet"));
}

TEST_CASE("a tumor hemisphere without brain is refused", "[preop]") {
  const LabelParameters n;
  LabelVolume v = test::synthetic_labels(4.0);
  for (std::int64_t k = 0; k < v.size[2]; ++k)
    for (std::int64_t j = 0; j < v.size[1]; ++j)
      for (std::int64_t i = 0; i < v.size[0]; ++i) {
        auto& l = v.at(i, j, k);
        if (l == n.brain && v.ras_of_index(double(i), double(j), double(k))[0] > 0) l = 0;
      }
  CHECK_THROWS_WITH(select_model_domain(v, n), Catch::Contains("hemisphere has no brain voxel"));
}
