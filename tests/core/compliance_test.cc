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
