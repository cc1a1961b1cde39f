#include "core/barycentric_mapping.h"
#include "core/corotational_fem.h"
#include "test_meshes.h"

#include <catch2/catch.hpp>

#include <random>

using namespace brainshift;

TEST_CASE("barycentric mapping is exact for linear fields, inside and outside the mesh", "[mapping]") {
  const TetMesh mesh = test::box(4, 3, 2, 4, 3, 2);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> inside_x(0, 4), inside_y(0, 3), inside_z(0, 2);
  Positions points(60, 3);
  for (int i = 0; i < 50; ++i) points.row(i) << inside_x(rng), inside_y(rng), inside_z(rng);
  for (int i = 50; i < 60; ++i) points.row(i) << inside_x(rng), inside_y(rng), 2.5 + 0.1 * i;  // above the box
  const BarycentricMapping mapping(mesh, points);
  CHECK(mapping.outside_count() == 10);
  for (int i = 0; i < 50; ++i) {
    const auto& a = mapping.attachment(i);
    CHECK(a.inside);
    for (double w : a.weights) CHECK(w >= -1e-10);
  }
  // u(x) = A x + b on the nodes maps to u(p) = A p + b at every point (eq. 5).
  Eigen::Matrix3d a;
  a << 0.1, 0.2, -0.3, 0.0, 0.5, 0.1, -0.2, 0.3, 0.4;
  const Eigen::RowVector3d b(1, 2, 3);
  const Positions nodes = (mesh.rest_positions_mm * a.transpose()).rowwise() + b;
  const Positions mapped = mapping.apply(nodes);
  const Positions expected = (points * a.transpose()).rowwise() + b;
  CHECK((mapped - expected).cwiseAbs().maxCoeff() < 1e-10);
  // Rest positions map onto the points themselves.
  CHECK((mapping.apply(mesh.rest_positions_mm) - points).cwiseAbs().maxCoeff() < 1e-10);
}

TEST_CASE("J^T conserves virtual work and matches the sparse Jacobian", "[mapping]") {
  const TetMesh mesh = test::box(2, 2, 2, 2, 2, 2);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 2);
  Positions points(20, 3);
  for (int i = 0; i < 20; ++i) points.row(i) << u(rng), u(rng), u(rng);
  const BarycentricMapping mapping(mesh, points);
  const Eigen::SparseMatrix<double> j = mapping.jacobian(mesh.node_count());
  const Eigen::VectorXd du_nodes = Eigen::VectorXd::Random(3 * mesh.node_count());
  const Eigen::VectorXd f_col = Eigen::VectorXd::Random(3 * points.rows());
  const Eigen::VectorXd f_nodes = mapping.apply_transpose(f_col, mesh.node_count());
  // (J du) . f = du . (J^T f): the forces do the same work on both models (eq. 6).
  CHECK((j * du_nodes).dot(f_col) == Approx(du_nodes.dot(f_nodes)).epsilon(1e-12));
  CHECK((Eigen::VectorXd(j.transpose() * f_col) - f_nodes).norm() < 1e-12);
  const Eigen::VectorXd mapped = flatten(mapping.apply(unflatten(du_nodes)));
  CHECK((mapped - j * du_nodes).norm() < 1e-12);
}
