#include "core/constraint_detection.h"
#include "core/procedural_mesh.h"

#include <catch2/catch.hpp>

#include <algorithm>

using namespace brainshift;

namespace {

VesselPairing pairing(int us_point, int segment, double distance) {
  VesselPairing p;
  p.us_point = us_point;
  p.segment = segment;
  p.distance_mm = distance;
  p.q_mm = Eigen::Vector3d::Zero();
  return p;
}

// The square [0, 10]^2 at height z as a 1 mm grid of 11 x 11 nodes, two triangles a
// cell, facing +z (outward, the brain below) or -z.
SurfaceMesh grid_square(double z, bool facing_up) {
  SurfaceMesh plane;
  plane.vertices_mm.resize(121, 3);
  for (int i = 0; i <= 10; ++i)
    for (int j = 0; j <= 10; ++j) plane.vertices_mm.row(11 * i + j) << j, i, z;
  plane.triangles.resize(200, 3);
  int f = 0;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j) {
      const int a = 11 * i + j;
      if (facing_up) {
        plane.triangles.row(f++) << a, a + 1, a + 12;
        plane.triangles.row(f++) << a, a + 12, a + 11;
      } else {
        plane.triangles.row(f++) << a, a + 12, a + 1;
        plane.triangles.row(f++) << a, a + 11, a + 12;
      }
    }
  return plane;
}

// A 3 x 3 footprint with spacing 2.5 mm over the middle of the square, at height z.
Positions footprint_grid(double z) {
  Positions p(9, 3);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) p.row(3 * i + j) << 2.5 + 2.5 * j, 2.5 + 2.5 * i, z;
  return p;
}

const ProbeRowOptions kProbeOptions{2.5, 0.02, 1.5, 25};

// An MRA vessel along x: points at x = 0, 10, 20 mm, segments 0 (0-10) and 1 (10-20).
VesselSkeleton straight_vessel() {
  VesselSkeleton mra;
  mra.points_mm.resize(3, 3);
  mra.points_mm << 0, 0, 0, 10, 0, 0, 20, 0, 0;
  mra.edges.resize(2, 2);
  mra.edges << 0, 1, 1, 2;
  return mra;
}

}  // namespace

TEST_CASE("outlier filter keeps the nearest pairing per segment, then median +- d_t", "[detection]") {
  // Segment 0 is claimed by US points 0 (1.0 mm) and 1 (0.5 mm): point 1 wins.
  // Distances kept per segment: 0.5, 1.2, 1.4, 5.0 -> median 1.3; with d_t = 1.5 the
  // window is [-0.2, 2.8], which rejects the 5.0 mm pairing (a vessel seen in US only).
  std::vector<VesselPairing> candidates = {pairing(0, 0, 1.0), pairing(1, 0, 0.5), pairing(2, 1, 1.2),
                                           pairing(3, 2, 1.4), pairing(4, 3, 5.0)};
  VesselFilterReport report;
  const auto kept = filter_vessel_pairings(candidates, 1.5, &report);
  CHECK(report.candidates == 5);
  CHECK(report.rejected_same_segment == 1);
  CHECK(report.rejected_distance == 1);
  CHECK(report.median_distance_mm == Approx(1.3));
  REQUIRE(kept.size() == 3);
  CHECK(kept[0].us_point == 1);
  CHECK(kept[1].us_point == 2);
  CHECK(kept[2].us_point == 3);
}

TEST_CASE("outlier filter window is symmetric: too-close pairings are rejected too", "[detection]") {
  // Distances 4, 4.2, 4.4, 0.1: median 4.1; window [2.6, 5.6] rejects 0.1.
  std::vector<VesselPairing> candidates = {pairing(0, 0, 4.0), pairing(1, 1, 4.2), pairing(2, 2, 4.4),
                                           pairing(3, 3, 0.1)};
  VesselFilterReport report;
  const auto kept = filter_vessel_pairings(candidates, 1.5, &report);
  CHECK(report.rejected_distance == 1);
  CHECK(kept.size() == 3);
  for (const auto& k : kept) CHECK(k.us_point != 3);
  CHECK(filter_vessel_pairings({}, 1.5, &report).empty());
}

TEST_CASE("dura rows: normal into the brain, delta >= 0 inside and < 0 outside", "[detection]") {
  const SurfaceMesh dura = make_ellipsoid_surface(Eigen::Vector3d::Constant(30), 2);
  const PnTriangleSurface pn(dura);
  Positions x = dura.vertices_mm;
  int top = 0;
  for (int v = 0; v < x.rows(); ++v) if (x(v, 2) > x(top, 2)) top = v;  // the pole (0, 0, 30)
  std::vector<ConstraintRow> rows;
  x(top, 2) -= 1.0;  // 1 mm inside
  const Positions normals = vertex_normals(dura);
  detect_dura_contacts(pn, normals, x, {top}, ConstraintKind::kDuraUnilateral, rows);
  x(top, 2) += 2.0;  // 1 mm outside
  detect_dura_contacts(pn, normals, x, {top}, ConstraintKind::kDuraBilateral, rows);
  REQUIRE(rows.size() == 2);
  CHECK(rows[0].normal.z() == Approx(-1).margin(1e-6));
  CHECK(rows[0].violation_mm == Approx(1.0).margin(1e-6));
  CHECK(rows[0].is_unilateral());
  CHECK(rows[1].violation_mm == Approx(-1.0).margin(1e-6));
  CHECK_FALSE(rows[1].is_unilateral());
  CHECK_FALSE(rows[1].is_bounded());
}

TEST_CASE("probe rows: one unilateral row per boundary node under the face, along the beam", "[detection]") {
  const SurfaceMesh plane = grid_square(0, true);
  const Positions footprint = footprint_grid(-1);  // the face 1 mm under the surface
  const Eigen::Vector3d beam = probe_face_normal(footprint, Eigen::Vector3d(5, 5, -20));
  std::vector<int> nodes = {7};  // appended to
  std::vector<ConstraintRow> rows;
  const ProbeFilterReport report =
      detect_probe_contacts(plane.triangles, plane.vertices_mm, footprint, beam, kProbeOptions, 100, nodes, rows);
  // Nodes within 3/4 h = 1.875 mm across the beam of a footprint point: x, y in 1..9
  // but the four corners (1, 1) ... (9, 9), 2.12 mm from the nearest point.
  CHECK(report.candidates == 77);
  CHECK(report.rejected_outliers == 0);
  CHECK(report.median_depth_mm == Approx(-1));
  REQUIRE(rows.size() == 77);
  REQUIRE(nodes.size() == 78);
  for (std::size_t j = 0; j < rows.size(); ++j) {
    const ConstraintRow& row = rows[j];
    CHECK(row.kind == ConstraintKind::kProbe);
    CHECK(row.vertex_count == 1);
    CHECK(row.vertices[0] == 101 + static_cast<int>(j));
    CHECK(nodes[j + 1] == row.source);
    const Eigen::Vector3d x = plane.vertices_mm.row(row.source).transpose();
    CHECK(x.x() >= 1);
    CHECK(x.x() <= 9);
    CHECK(row.normal.z() == Approx(-1));
    CHECK(row.violation_mm == Approx(-1));  // the surface must go down by 1 mm
    CHECK(row.is_unilateral());
    // An interior node carries a third of six 0.5 mm^2 triangles: f_beta 1 / h^2.
    CHECK(row.upper_force_n == Approx(0.02 / 6.25));
  }
  CHECK_THROWS_WITH(detect_probe_contacts(plane.triangles, plane.vertices_mm, footprint, 2 * beam, kProbeOptions, 0,
                                          nodes, rows),
                    Catch::Contains("unit vector"));
  CHECK_THROWS_WITH(detect_probe_contacts(plane.triangles, plane.vertices_mm, footprint, beam, {2.5, 0, 1.5, 25}, 0,
                                          nodes, rows),
                    Catch::Contains("force bound"));
}

TEST_CASE("probe rows: nodes facing away are not under the face, depth outliers are rejected", "[detection]") {
  // The brain as a 6 mm slab: its top faces the probe, its bottom faces away.
  const SurfaceMesh top = grid_square(0, true), bottom = grid_square(-6, false);
  Positions x(242, 3);
  x << top.vertices_mm, bottom.vertices_mm;
  Triangles faces(400, 3);
  faces << top.triangles, bottom.triangles.array() + 121;
  x(11 * 5 + 5, 2) = 8;  // one node 8 mm above the others, 9 mm above the face (a mesh spike)
  const Positions footprint = footprint_grid(-1);
  const Eigen::Vector3d beam = probe_face_normal(footprint, Eigen::Vector3d(5, 5, -3));
  std::vector<int> nodes;
  std::vector<ConstraintRow> rows;
  const ProbeFilterReport report = detect_probe_contacts(faces, x, footprint, beam, kProbeOptions, 0, nodes, rows);
  CHECK(report.candidates <= 77);  // none of the bottom
  CHECK(report.candidates >= 69);  // the spike's 8 neighbours may turn sideways
  for (int node : nodes) CHECK(node < 121);
  // The spike is 9 mm deep against the median -1 mm, outside max(d_t, 3 sigma) = 1.5 mm.
  CHECK(report.rejected_outliers == 1);
  CHECK(std::find(nodes.begin(), nodes.end(), 11 * 5 + 5) == nodes.end());
  CHECK(static_cast<int>(rows.size()) == report.kept());
}

TEST_CASE("probe rows: no row where the footprint dips into a sulcus, a tilted face is not rough", "[detection]") {
  const SurfaceMesh plane = grid_square(0, true);
  const Eigen::Vector3d beam(0, 0, -1);
  // A face 1 mm under the surface, sampled every 1 mm over [1, 9]^2, with a sulcus along
  // x = 5 where the footprint lies 8 mm deeper.
  Positions grooved(81, 3), tilted(81, 3);
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 9; ++j) {
      const double x = 1 + j, y = 1 + i;
      grooved.row(9 * i + j) << x, y, j == 4 ? -9.0 : -1.0;
      tilted.row(9 * i + j) << x, y, -1 - 0.4 * x;  // 22 degrees: a slope, not a roughness
    }
  const int centre = 11 * 5 + 5;
  ProbeRowOptions options = kProbeOptions;
  std::vector<int> nodes;
  std::vector<ConstraintRow> rows;
  const ProbeFilterReport report = detect_probe_contacts(plane.triangles, plane.vertices_mm, grooved, beam, options,
                                                         0, nodes, rows);
  CHECK(report.candidates == 121);
  CHECK(report.rejected_rough > 0);
  CHECK(report.kept() == static_cast<int>(rows.size()));
  CHECK(std::find(nodes.begin(), nodes.end(), centre) == nodes.end());
  for (const ConstraintRow& row : rows) {
    // The rows left stand on the flat face beside the sulcus, within a millimetre of it.
    CHECK(std::abs(plane.vertices_mm(row.source, 0) - 5) >= 2);
    CHECK(row.violation_mm == Approx(-1).margin(1.0));
  }
  // Without the limit the plane over the sulcus averages its depth in, and presses the
  // node above it deeper than the face beside it.
  options.face_roughness_limit_mm = 100;
  nodes.clear();
  rows.clear();
  const ProbeFilterReport unlimited = detect_probe_contacts(plane.triangles, plane.vertices_mm, grooved, beam,
                                                            options, 0, nodes, rows);
  CHECK(unlimited.rejected_rough == 0);
  const auto at_centre = std::find(nodes.begin(), nodes.end(), centre);
  REQUIRE(at_centre != nodes.end());
  CHECK(rows[at_centre - nodes.begin()].violation_mm < -2);
  // A tilted face is fitted by its plane, up to what the slope damping leaves: no node is
  // rejected as rough.
  options = kProbeOptions;
  nodes.clear();
  rows.clear();
  const ProbeFilterReport on_slope = detect_probe_contacts(plane.triangles, plane.vertices_mm, tilted, beam,
                                                           options, 0, nodes, rows);
  CHECK(on_slope.candidates == 121);
  CHECK(on_slope.rejected_rough == 0);
  options.face_roughness_limit_mm = 0;
  CHECK_THROWS_WITH(detect_probe_contacts(plane.triangles, plane.vertices_mm, tilted, beam, options, 0, nodes, rows),
                    Catch::Contains("face roughness limit"));
}

TEST_CASE("the probe face normal is the footprint plane's normal, turned into the brain", "[detection]") {
  Positions footprint(25, 3);  // a 5 x 5 patch on the tilted plane z = 0.5 x
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) footprint.row(5 * i + j) << 3.0 * i, 3.0 * j, 1.5 * i;
  const Eigen::Vector3d into_brain = Eigen::Vector3d(0.5, 0, -1).normalized();
  for (const Eigen::Vector3d& interior : {Eigen::Vector3d(6, 6, -40), Eigen::Vector3d(30, 6, -10)}) {
    CHECK(probe_face_normal(footprint, interior).dot(into_brain) == Approx(1).margin(1e-9));
  }
  // One point has no plane: the probe presses towards the brain's interior.
  const Positions one = footprint.topRows(1);
  CHECK((probe_face_normal(one, Eigen::Vector3d(0, 0, -10)) - Eigen::Vector3d(0, 0, -1)).norm() < 1e-12);
  CHECK_THROWS_WITH(probe_face_normal(Positions(0, 3), Eigen::Vector3d::Zero()), Catch::Contains("no footprint point"));
}

TEST_CASE("vessel rows: two normals orthogonal to the segment, bounded by f_max", "[detection]") {
  const VesselSkeleton mra = straight_vessel();
  Positions us(1, 3);
  us << 4, 1, 0;  // 1 mm from segment 0, at t = 0.4
  std::vector<ConstraintRow> rows;
  const auto report =
      detect_vessel_contacts(mra, mra.points_mm, 100, us, Positions(0, 3), Positions(0, 3), 1.5, 1e-3, rows);
  CHECK(report.kept() == 1);
  REQUIRE(rows.size() == 2);
  for (const auto& r : rows) {
    CHECK(r.normal.dot(Eigen::Vector3d::UnitX()) == Approx(0).margin(1e-12));
    CHECK(r.vertices[0] == 100);  // global numbering: offset + MRA point
    CHECK(r.weights[1] == Approx(0.4));
    CHECK(r.lower_force_n == -1e-3);
    CHECK(r.upper_force_n == 1e-3);
  }
  CHECK(rows[0].normal.dot(rows[1].normal) == Approx(0).margin(1e-12));
  CHECK(std::hypot(rows[0].violation_mm, rows[1].violation_mm) == Approx(1.0));
}

TEST_CASE("vessel rows paired in the rigidly fitted frame pull the right vessel, wherever it is now", "[detection]") {
  // Two parallel vessels 3 mm apart (A on y = 0, B on y = 3). The brain moved by +2 mm in
  // y: A's US image lies at y = 2, 1 mm from B and 2 mm from A at rest.
  VesselSkeleton mra;
  mra.points_mm.resize(4, 3);
  mra.points_mm << 0, 0, 0, 20, 0, 0, 0, 3, 0, 20, 3, 0;
  mra.edges.resize(2, 2);
  mra.edges << 0, 1, 2, 3;
  Positions us(1, 3);
  us << 5, 2, 0;
  std::vector<ConstraintRow> rows;
  // Nearest now (§6.2.4): vessel B.
  detect_vessel_contacts(mra, mra.points_mm, 0, us, Positions(0, 3), Positions(0, 3), 1.5, 1e-3, rows);
  REQUIRE(rows.size() == 2);
  CHECK(rows[0].vertices[0] == 2);
  // Through the rigid fit (it maps the US point back by the shift, to y = 0.1): vessel A,
  // pulled from where it is now (moved by 0.5 mm) to the US point.
  Positions mapped(1, 3);
  mapped << 5, 0.1, 0;
  Positions now = mra.points_mm;
  now.col(1).array() += 0.5;
  rows.clear();
  const VesselFilterReport report = detect_vessel_contacts(mra, now, 0, us, Positions(0, 3), mapped, 1.5, 1e-3, rows);
  CHECK(report.median_distance_mm == Approx(0.1));  // the fit's residual
  REQUIRE(rows.size() == 2);
  CHECK(rows[0].vertices[0] == 0);
  CHECK(rows[0].vertices[1] == 1);
  CHECK(rows[0].weights[1] == Approx(0.25));
  // delta = n . (q - p) with q = (5, 0.5, 0) now: 1.5 mm in all.
  CHECK(std::hypot(rows[0].violation_mm, rows[1].violation_mm) == Approx(1.5));
  CHECK_THROWS_WITH(detect_vessel_contacts(mra, now, 0, us, Positions(0, 3), Positions(2, 3), 1.5, 1e-3, rows),
                    Catch::Contains("pairing points"));
}

TEST_CASE("vessel rows of a point whose vessel the sweep's edge cuts: one-sided across the edge", "[detection]") {
  const VesselSkeleton mra = straight_vessel();
  Positions us(2, 3);
  us << 4, 1, 0.5,  // 1 mm into the sweep (+y) from segment 0 and 0.5 mm along the edge (z)
      14, 0, 1;     // its edge normal along the vessel: both rows stay
  Positions edge(2, 3);
  edge << 0.2, 1, 0, 1, 0, 0;
  edge.row(0).normalize();
  std::vector<ConstraintRow> rows;
  const auto report = detect_vessel_contacts(mra, mra.points_mm, 0, us, edge, Positions(0, 3), 1.5, 1e-3, rows);
  CHECK(report.kept() == 2);
  CHECK(report.edge_one_sided == 1);
  REQUIRE(rows.size() == 4);
  // The first point: a one-sided row out of the sweep (-y) and a bounded one along the edge (z).
  CHECK((rows[0].normal - Eigen::Vector3d(0, -1, 0)).norm() < 1e-12);
  CHECK(rows[0].lower_force_n == 0);
  CHECK(rows[0].upper_force_n == 1e-3);
  CHECK(rows[0].violation_mm == Approx(1.0));  // the MRA vessel lies beyond the point: satisfied
  CHECK(std::abs(rows[1].normal.z()) == Approx(1));
  CHECK(rows[1].lower_force_n == -1e-3);
  CHECK(std::abs(rows[1].violation_mm) == Approx(0.5));
  for (int r : {2, 3}) {
    CHECK(rows[r].lower_force_n == -1e-3);
    CHECK(rows[r].normal.dot(Eigen::Vector3d::UnitX()) == Approx(0).margin(1e-12));
  }
  // The same point 1 mm out of the sweep from the vessel: the row pushes the vessel out to it.
  us.row(0) << 4, -1, 0.5;
  rows.clear();
  detect_vessel_contacts(mra, mra.points_mm, 0, us.topRows(1), edge.topRows(1), Positions(0, 3), 1.5, 1e-3, rows);
  REQUIRE(rows.size() == 2);
  CHECK(rows[0].violation_mm == Approx(-1.0));
  CHECK_THROWS_WITH(
      detect_vessel_contacts(mra, mra.points_mm, 0, us, Positions(1, 3), Positions(0, 3), 1.5, 1e-3, rows),
      Catch::Contains("1 edge normals for 2 US vessel points"));
}
