#include "core/constraint_detection.h"
#include "core/procedural_mesh.h"

#include <catch2/catch.hpp>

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

// The z = 0 square [0, 10]^2 as two triangles facing +z (outward), the brain below.
SurfaceMesh square_facing_up() {
  SurfaceMesh plane;
  plane.vertices_mm.resize(4, 3);
  plane.vertices_mm << 0, 0, 0, 10, 0, 0, 10, 10, 0, 0, 10, 0;
  plane.triangles.resize(2, 3);
  plane.triangles << 0, 1, 2, 0, 2, 3;
  return plane;
}

const ProbeRowOptions kProbeOptions{0.02, 1.5};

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

TEST_CASE("probe rows: brain under the footprint gives delta >= 0, weights on the triangle", "[detection]") {
  const SurfaceMesh plane = square_facing_up();
  Positions footprint(2, 3);
  footprint << 7, 2, 0.5,  // above the surface (first triangle): no contact needed, delta > 0
      2, 7, -0.5;          // below it (second triangle): the surface must go down, delta < 0
  std::vector<ConstraintRow> rows;
  const Positions beams = probe_beam_directions(footprint, Eigen::Vector3d(5, 5, -20), 15.0);
  detect_probe_contacts(plane.triangles, plane.vertices_mm, footprint, beams, kProbeOptions, rows);
  REQUIRE(rows.size() == 2);
  CHECK(rows[0].normal.z() == Approx(-1));
  CHECK(rows[0].violation_mm == Approx(0.5));
  CHECK(rows[1].violation_mm == Approx(-0.5));
  CHECK(rows[0].weights[0] + rows[0].weights[1] + rows[0].weights[2] == Approx(1));
  CHECK(rows[0].is_unilateral());
  CHECK(rows[0].upper_force_n == kProbeOptions.max_force_n);
}

TEST_CASE("beam directions are the footprint plane's normal, turned into the brain", "[detection]") {
  Positions footprint(25, 3);  // a 5 x 5 patch on the tilted plane z = 0.5 x
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j) footprint.row(5 * i + j) << 3.0 * i, 3.0 * j, 1.5 * i;
  const Eigen::Vector3d into_brain = Eigen::Vector3d(0.5, 0, -1).normalized();
  for (const Eigen::Vector3d& interior : {Eigen::Vector3d(6, 6, -40), Eigen::Vector3d(30, 6, -10)}) {
    const Positions beams = probe_beam_directions(footprint, interior, 15.0);
    REQUIRE(beams.rows() == 25);
    for (int r = 0; r < 25; ++r) CHECK(beams.row(r).dot(into_brain) == Approx(1).margin(1e-9));
  }
}

TEST_CASE("probe rows push along the beam, at the beam's hit on the surface", "[detection]") {
  const SurfaceMesh plane = square_facing_up();
  Positions footprint(1, 3);
  footprint << 3, 5, -1;  // 1 mm under the surface: the surface must go down
  Positions beam(1, 3);
  beam.row(0) = Eigen::Vector3d(0.6, 0, -0.8).transpose();  // oblique probe
  std::vector<ConstraintRow> rows;
  detect_probe_contacts(plane.triangles, plane.vertices_mm, footprint, beam, kProbeOptions, rows);
  REQUIRE(rows.size() == 1);
  CHECK((rows[0].normal - beam.row(0).transpose()).norm() == Approx(0).margin(1e-12));
  // The line (3, 5, -1) + t (0.6, 0, -0.8) meets z = 0 at t = -1.25, at (2.25, 5, 0).
  Eigen::Vector3d q = Eigen::Vector3d::Zero();
  for (int a = 0; a < 3; ++a) q += rows[0].weights[a] * plane.vertices_mm.row(rows[0].vertices[a]).transpose();
  CHECK((q - Eigen::Vector3d(2.25, 5, 0)).norm() == Approx(0).margin(1e-9));
  CHECK(rows[0].violation_mm == Approx(-1.25));
  CHECK_THROWS_WITH(detect_probe_contacts(plane.triangles, plane.vertices_mm, footprint, Positions(0, 3), kProbeOptions, rows),
                    Catch::Contains("beam directions"));
  CHECK_THROWS_WITH(detect_probe_contacts(plane.triangles, plane.vertices_mm, footprint, beam, {0, 1.5}, rows),
                    Catch::Contains("force bound"));
}

TEST_CASE("probe rows: one row per triangle, the deepest, depths far from the median rejected", "[detection]") {
  const SurfaceMesh plane = square_facing_up();
  // Four points on the first triangle (x > y), depths 0.5 to 2 mm; one on the second at
  // 1 mm; one 9 mm deep on the second: an extraction outlier.
  Positions footprint(6, 3);
  footprint << 6, 1, -0.5, 7, 2, -2, 8, 3, -1, 9, 4, -1.5, 2, 5, -1, 3, 8, -9;
  Positions beams(6, 3);
  beams.rowwise() = Eigen::RowVector3d(0, 0, -1);
  std::vector<ConstraintRow> rows;
  const ProbeFilterReport report =
      detect_probe_contacts(plane.triangles, plane.vertices_mm, footprint, beams, kProbeOptions, rows);
  CHECK(report.candidates == 6);
  // Per triangle the deepest: -2 (point 1) on the first; -9 (point 5) beats -1 (point 4)
  // on the second, then the median of {-2, -9} is -5.5 and both lie 3.5 mm from it,
  // outside d_t = 1.5 mm but inside 3 sigma = 3 x 1.4826 x 3.5 mm: both kept.
  CHECK(report.merged_same_triangle == 4);
  CHECK(report.rejected_outliers == 0);
  REQUIRE(rows.size() == 2);
  CHECK(rows[0].source == 1);
  CHECK(rows[1].source == 5);

  // A finer surface (the square as 8 triangles) puts the rows on more triangles; the one
  // 9 mm deep is then far outside the median window.
  SurfaceMesh fine;
  fine.vertices_mm.resize(9, 3);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) fine.vertices_mm.row(3 * i + j) << 5.0 * j, 5.0 * i, 0;
  fine.triangles.resize(8, 3);
  int f = 0;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const int a = 3 * i + j;
      fine.triangles.row(f++) << a, a + 1, a + 4;
      fine.triangles.row(f++) << a, a + 4, a + 3;
    }
  Positions spread(5, 3);  // one point in each of five triangles, the last the outlier
  spread << 4, 1, -1, 1, 4, -1.2, 9, 6, -0.8, 6, 9, -1.1, 9, 1, -9;
  Positions down(5, 3);
  down.rowwise() = Eigen::RowVector3d(0, 0, -1);
  rows.clear();
  const ProbeFilterReport r2 = detect_probe_contacts(fine.triangles, fine.vertices_mm, spread, down, kProbeOptions, rows);
  CHECK(r2.merged_same_triangle == 0);
  CHECK(r2.rejected_outliers == 1);
  CHECK(r2.median_depth_mm == Approx(-1.1));
  CHECK(rows.size() == 4);
  for (const ConstraintRow& row : rows) CHECK(row.source != 4);
}
TEST_CASE("vessel rows: two normals orthogonal to the segment, bounded by f_max", "[detection]") {
  VesselSkeleton mra;
  mra.points_mm.resize(3, 3);
  mra.points_mm << 0, 0, 0, 10, 0, 0, 20, 0, 0;
  mra.edges.resize(2, 2);
  mra.edges << 0, 1, 1, 2;
  Positions us(1, 3);
  us << 4, 1, 0;  // 1 mm from segment 0, at t = 0.4
  std::vector<ConstraintRow> rows;
  const auto report = detect_vessel_contacts(mra, mra.points_mm, 100, us, 1.5, 1e-3, rows);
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
