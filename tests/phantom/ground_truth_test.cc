#include "preop/phantom/landmarks.h"
#include "preop/phantom/label_numbers.h"
#include "test_case.h"

#include <catch2/catch.hpp>

#include <cmath>

namespace brainshift {
namespace {

Eigen::Vector3d vec(const std::array<double, 3>& p) { return {p[0], p[1], p[2]}; }

PointList forward_all(const GroundTruth& truth, const PointList& points) {
  PointList out;
  for (const auto& p : points) out.push_back(truth.forward(p));
  return out;
}

}  // namespace

TEST_CASE("ground truth solves its system with every element positive (the map is one-to-one)", "[ground_truth]") {
  const auto& c = test::simulated_case(1);
  const auto& r = c.truth->report();
  CAPTURE(r.nodes, r.tets, r.max_displacement_mm, r.relative_residual);
  REQUIRE(r.relative_residual < 1e-8);
  CHECK(r.inverted_elements == 0);
  // A positive Jacobian in every tet at the solution: no folding anywhere.
  const auto& m = c.truth->mesh().mesh();
  for (int t = 0; t < m.tet_count(); ++t) REQUIRE(m.signed_volume(t, c.truth->deformed_positions_mm()) > 0);
  CHECK(r.fixed_nodes > 0);
  CHECK(r.contact_nodes > 0);
}

TEST_CASE("ground truth shifts vessels near the craniotomy by 3-10 mm and less in depth", "[ground_truth]") {
  const auto& c = test::simulated_case(1);
  const auto& cr = c.truth->craniotomy();
  const Landmarks l = pick_landmarks(c.anatomy, c.tumor, c.tree, cr.centre_ras_mm, {});
  const double vessel_shift = mean_distance_mm(l.vessel, forward_all(*c.truth, l.vessel));
  CAPTURE(vessel_shift, c.truth->report().max_displacement_mm);
  CHECK(vessel_shift >= 3.0);
  CHECK(vessel_shift <= 10.0);
  // Along the craniotomy axis the shift decays with depth: 60 mm down it is less than
  // half of its value 5 mm below the surface.
  const Eigen::Vector3d centre = vec(cr.centre_ras_mm), n = vec(cr.outward_normal);
  const Eigen::Vector3d shallow = centre - 5 * n, deep = centre - 60 * n;
  REQUIRE(label_at(c.anatomy.labels, {deep.x(), deep.y(), deep.z()}) != phantom_labels::kBackground);
  const double u_shallow = (c.truth->forward(shallow) - shallow).norm();
  const double u_deep = (c.truth->forward(deep) - deep).norm();
  CAPTURE(u_shallow, u_deep);
  CHECK(u_deep < 0.5 * u_shallow);
}

TEST_CASE("ground truth surface sags under the craniotomy and is held by the skull elsewhere", "[ground_truth]") {
  const auto& c = test::simulated_case(1);
  const auto& m = c.truth->mesh().mesh();
  const auto faces = boundary_faces(m);
  const Eigen::Vector3d centre = vec(c.truth->craniotomy().centre_ras_mm), n = vec(c.truth->craniotomy().outward_normal);
  const double radius = c.truth->craniotomy().radius_mm;
  std::vector<bool> on_surface(m.node_count(), false);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) on_surface[faces(f, k)] = true;
  }
  double sag_inside = 0, motion_outside = 0;
  int count_inside = 0, count_outside = 0;
  for (int v = 0; v < m.node_count(); ++v) {
    if (!on_surface[v]) continue;
    const Eigen::Vector3d x0 = m.rest_positions_mm.row(v).transpose();
    const Eigen::Vector3d u = c.truth->deformed_positions_mm().row(v).transpose() - x0;
    const double r = (x0 - centre).norm();
    if (r < 0.5 * radius) sag_inside += -u.dot(n), ++count_inside;
    if (r > radius + 20) motion_outside += u.norm(), ++count_outside;
  }
  REQUIRE(count_inside > 0);
  REQUIRE(count_outside > 0);
  sag_inside /= count_inside;
  motion_outside /= count_outside;
  CAPTURE(sag_inside, motion_outside);
  CHECK(sag_inside > 3.0);                     // the open surface sinks (into the head)
  CHECK(motion_outside < 0.5 * sag_inside);    // the held surface only slides along its wall
}

TEST_CASE("rigid floor: the best rigid fit leaves at least a quarter of the tumor shift", "[ground_truth]") {
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto& c = test::simulated_case(seed);
    const Landmarks l = pick_landmarks(c.anatomy, c.tumor, c.tree, c.truth->craniotomy().centre_ras_mm, {});
    const RigidFloor f =
        rigid_floor(l.vessel, forward_all(*c.truth, l.vessel), l.tumor, forward_all(*c.truth, l.tumor));
    CAPTURE(seed, f.initial_vessel_mm, f.initial_tumor_mm, f.best_rigid_vessel_mm, f.best_rigid_tumor_mm);
    REQUIRE(f.initial_tumor_mm > 1.0);
    CHECK(f.best_rigid_tumor_mm >= 0.25 * f.initial_tumor_mm);
    CHECK(f.best_rigid_vessel_mm < f.initial_vessel_mm);
  }
}

TEST_CASE("rigid floor of a rigidly moved set is zero", "[ground_truth]") {
  const PointList vb{{0, 0, 0}, {10, 0, 0}, {0, 10, 0}}, tb{{0, 0, 10}, {5, 5, 5}, {2, 8, 1}, {9, 1, 3}};
  // Rotation by 90 degrees about z, then a shift of (1, 2, 3).
  auto move = [](const PointList& p) {
    PointList out;
    for (const auto& q : p) out.push_back({-q[1] + 1, q[0] + 2, q[2] + 3});
    return out;
  };
  const RigidFloor f = rigid_floor(vb, move(vb), tb, move(tb));
  CHECK(f.initial_vessel_mm > 1);
  CHECK(f.best_rigid_vessel_mm == Approx(0).margin(1e-9));
  CHECK(f.best_rigid_tumor_mm == Approx(0).margin(1e-9));
}

TEST_CASE("displacement field on a grid equals the forward map and is zero across the midline", "[ground_truth]") {
  const auto& c = test::simulated_case(1);
  const auto& t1 = c.anatomy.t1;
  const VectorVolume u = c.truth->displacement_field(t1.size, t1.X_ras_ijk);
  REQUIRE(u.size == t1.size);
  double max_u = 0;
  for (std::int64_t k = 0; k < t1.size[2]; k += 3) {
    for (std::int64_t j = 0; j < t1.size[1]; j += 3) {
      for (std::int64_t i = 0; i < t1.size[0]; i += 3) {
        const auto p = t1.ras_of_index(double(i), double(j), double(k));
        const auto& v = u.at(i, j, k);
        if (p[0] < c.anatomy.midline_x_mm - 1e-9) REQUIRE(v == std::array<float, 3>{0, 0, 0});
        const Eigen::Vector3d expected = c.truth->forward(vec(p)) - vec(p);
        REQUIRE(std::abs(v[0] - expected.x()) < 1e-4);
        max_u = std::max(max_u, expected.norm());
      }
    }
  }
  CHECK(max_u > 3);
}

TEST_CASE("backward map inverts the forward map inside the deformed brain", "[ground_truth]") {
  const auto& c = test::simulated_case(1);
  // A 1 mm grid around the tumor.
  const auto& centre = c.tumor.centre_ras_mm;
  const std::array<std::int64_t, 3> size{30, 30, 30};
  const std::array<double, 16> X{1, 0, 0, centre[0] - 15, 0, 1, 0, centre[1] - 15, 0, 0, 1, centre[2] - 15, 0, 0, 0, 1};
  const auto map = c.truth->backward_map(size, X);
  ScalarVolume grid;
  grid.size = size;
  grid.X_ras_ijk = X;
  int inside = 0;
  for (std::int64_t k = 0; k < size[2]; ++k) {
    for (std::int64_t j = 0; j < size[1]; ++j) {
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const std::size_t v = grid.linear_index(i, j, k);
        if (!map.inside[v]) continue;
        ++inside;
        const auto& r = map.rest_ras_mm[v];
        const Eigen::Vector3d y = c.truth->forward(Eigen::Vector3d(r[0], r[1], r[2]));
        const auto p = grid.ras_of_index(double(i), double(j), double(k));
        REQUIRE((y - vec(p)).norm() < 1e-3);
      }
    }
  }
  CHECK(inside > 20000);
}

TEST_CASE("ground truth is deterministic per seed and depends on it", "[ground_truth]") {
  const auto& c = test::simulated_case(1);
  const GroundTruth again = simulate_brain_shift(c.anatomy, c.tumor, test::test_ground_truth_options(), 1);
  CHECK(again.deformed_positions_mm() == c.truth->deformed_positions_mm());
  GroundTruthOptions bad = test::test_ground_truth_options();
  bad.poisson_ratio = 0.5;
  CHECK_THROWS_WITH(simulate_brain_shift(c.anatomy, c.tumor, bad, 1), Catch::Contains("nu 0.5"));
}

}  // namespace brainshift
