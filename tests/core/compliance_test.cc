#include "core/barycentric_mapping.h"
#include "core/compliance.h"
#include "core/corotational_fem.h"
#include "test_meshes.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <catch2/catch.hpp>

#include <random>

using namespace brainshift;

TEST_CASE("precomputed compliance equals J K0^-1 J^T from a dense inverse", "[compliance]") {
  const TetMesh mesh = test::box(4, 2, 2, 4, 2, 2, {1.5e-3, 0.45});
  const CorotationalFem fem(mesh);
  const std::vector<int> fixed = test::nodes_at(mesh, 0, 0.0);
  const SparseCholesky k0(fem.rest_stiffness(), fixed);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> ux(0, 4), uy(0, 2);
  Positions points(12, 3);
  for (int i = 0; i < 12; ++i) points.row(i) << ux(rng), uy(rng), uy(rng);
  const BarycentricMapping mapping(mesh, points);
  const Eigen::SparseMatrix<double> j = mapping.jacobian(mesh.node_count());
  const Compliance c(k0, j, 5);  // small blocks: exercise the block loop
  // Dense reference with the same elimination of fixed DOFs.
  Eigen::MatrixXd k = Eigen::MatrixXd(fem.rest_stiffness());
  for (int n : fixed) {
    for (int a = 0; a < 3; ++a) {
      k.row(3 * n + a).setZero();
      k.col(3 * n + a).setZero();
      k(3 * n + a, 3 * n + a) = 1;
    }
  }
  Eigen::MatrixXd kinv = k.inverse();
  for (int n : fixed) {
    for (int a = 0; a < 3; ++a) {
      kinv.row(3 * n + a).setZero();
      kinv.col(3 * n + a).setZero();
    }
  }
  const Eigen::MatrixXd expected = Eigen::MatrixXd(j) * kinv * Eigen::MatrixXd(j.transpose());
  const Eigen::MatrixXd got = c.matrix().cast<double>();
  REQUIRE(expected.norm() > 0);
  // Float storage: relative rounding 6e-8 per entry.
  CHECK((got - expected).norm() <= 1e-6 * expected.norm());
  CHECK((got - got.transpose()).norm() == 0);

  // Effect of the float storage on a constraint solve: bilateral rows on every vertex
  // along the three axes, lambda = -W^-1 delta from the float C against the double one.
  const int rows = static_cast<int>(got.rows());
  Eigen::VectorXd delta = Eigen::VectorXd::LinSpaced(rows, -1.0, 1.0);
  const Eigen::VectorXd lambda_float = -got.ldlt().solve(delta);
  const Eigen::VectorXd lambda_double = -expected.ldlt().solve(delta);
  const double relative = (lambda_float - lambda_double).norm() / lambda_double.norm();
  CAPTURE(relative);
  CHECK(relative < 1e-4);
}

TEST_CASE("extended compliance appends FE nodes moving along one direction, built anew or from a previous one",
          "[compliance]") {
  const TetMesh mesh = test::box(4, 2, 2, 4, 2, 2, {1.5e-3, 0.45});
  const CorotationalFem fem(mesh);
  const SparseCholesky k0(fem.rest_stiffness(), test::nodes_at(mesh, 0, 0.0));
  Positions points(6, 3);
  points << 1, 1, 1, 2, 0.5, 1.5, 3, 1.5, 0.5, 3.5, 1, 1, 0.5, 1.5, 1.5, 2.5, 0.5, 0.5;
  const BarycentricMapping mapping(mesh, points);
  const Eigen::SparseMatrix<double> j = mapping.jacobian(mesh.node_count());
  const Compliance c(k0, j);
  const Eigen::Vector3d d = Eigen::Vector3d(0.2, -0.4, 1).normalized();
  // Nodes as collision vertices: [J; E] K0^-1 [J; E]^T, with E selecting all their DOFs;
  // the extension holds its blocks with the appended side projected on d.
  const std::vector<int> nodes = {mesh.node_count() - 1, 7, mesh.node_count() - 5};
  Eigen::MatrixXd stacked = Eigen::MatrixXd::Zero(j.rows() + 9, j.cols());
  stacked.topRows(j.rows()) = Eigen::MatrixXd(j);
  for (int s = 0; s < 3; ++s)
    for (int a = 0; a < 3; ++a) stacked(j.rows() + 3 * s + a, 3 * nodes[s] + a) = 1;
  const Eigen::MatrixXd expected = stacked * k0.solve(Eigen::MatrixXd(stacked.transpose()));
  const Eigen::Matrix3d along_d = d * d.transpose();
  const auto matches = [&](const ExtendedCompliance& x, const std::vector<int>& order) {
    // order[s]: the slot in `nodes` of x's vertex P + s.
    REQUIRE(x.vertex_count() == 6 + static_cast<int>(order.size()));
    const auto index = [&](int v) { return v < 6 ? v : 6 + order[v - 6]; };
    const auto projector = [&](int v) -> Eigen::Matrix3d { return v < 6 ? Eigen::Matrix3d::Identity() : along_d; };
    const auto reference = [&](int a, int b) -> Eigen::Matrix3d {
      return projector(a) * expected.block<3, 3>(3 * index(a), 3 * index(b)) * projector(b);
    };
    double worst = 0;
    for (int a = 0; a < x.vertex_count(); ++a) {
      for (int b = 0; b < x.vertex_count(); ++b) worst = std::max(worst, (x.block(a, b) - reference(a, b)).norm());
      const Eigen::Vector3d v(0.3, -1, 2);
      Eigen::VectorXd column = Eigen::VectorXd::Zero(3 * x.vertex_count());
      x.add_times(a, v, column);
      for (int b = 0; b < x.vertex_count(); ++b) {
        worst = std::max(worst, (column.segment<3>(3 * b) - reference(b, a) * v).norm());
      }
    }
    CHECK(worst < 1e-6 * expected.norm());  // the base block is stored in float
  };
  const ExtendedCompliance fresh(c, k0, j, nodes, d);
  CHECK(fresh.solved_nodes() == 3);
  matches(fresh, {0, 1, 2});
  // From a previous one over nodes 1 and 0 (in another order): only node 2 is solved for.
  const ExtendedCompliance previous(c, k0, j, {nodes[1], nodes[0]}, d);
  const ExtendedCompliance reused(c, k0, j, {nodes[2], nodes[0], nodes[1]}, d, &previous);
  CHECK(reused.solved_nodes() == 1);
  matches(reused, {2, 0, 1});
  // A previous one along another direction holds nothing of use.
  const ExtendedCompliance other(c, k0, j, {nodes[1]}, Eigen::Vector3d::UnitX());
  CHECK(ExtendedCompliance(c, k0, j, {nodes[1], nodes[2]}, d, &other).solved_nodes() == 2);
  const ExtendedCompliance none(c);
  CHECK(none.vertex_count() == 6);
  matches(none, {});
  CHECK_THROWS_WITH(ExtendedCompliance(c, k0, j, {mesh.node_count()}, d), Catch::Contains("outside the mesh"));
  CHECK_THROWS_WITH(ExtendedCompliance(c, k0, j, {nodes[0]}, 2 * d), Catch::Contains("not a unit vector"));

  // W on rows along +-d on the appended vertices equals the full extension's.
  std::vector<ConstraintRow> rows(3);
  rows[0].vertex_count = 1;
  rows[0].vertices = {6, 0, 0};
  rows[0].weights = {1, 0, 0};
  rows[0].normal = -d;
  rows[1] = rows[0];
  rows[1].vertices = {8, 0, 0};
  rows[1].normal = d;
  rows[2].vertex_count = 1;
  rows[2].vertices = {2, 0, 0};
  rows[2].weights = {1, 0, 0};
  rows[2].normal = Eigen::Vector3d(1, 1, 0).normalized();
  DelassusOperator w(fresh, rows);
  for (int a = 0; a < 3; ++a) {
    for (int b = 0; b < 3; ++b) {
      const double full = rows[a].normal.dot(expected.block<3, 3>(3 * (rows[a].vertices[0]), 3 * rows[b].vertices[0]) *
                                             rows[b].normal);
      CHECK(w.column(b)[a] == Approx(full).epsilon(1e-5));
    }
    CHECK(w.diagonal(a) == Approx(w.column(a)[a]).epsilon(1e-6));  // float base block
  }
  rows[1].normal = Eigen::Vector3d::UnitX();
  CHECK_THROWS_WITH(DelassusOperator(fresh, rows), Catch::Contains("off the direction its compliance holds"));
}
