#include "core/projected_gauss_seidel.h"

#include "box_mlcp_problems.h"

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>

#include <random>

using namespace brainshift;
using namespace brainshift::test;

TEST_CASE("PGS matches the direct KKT solution on bilateral rows", "[pgs]") {
  SmallProblem p = make_problem({{-kInf, kInf}, {-kInf, kInf}, {-kInf, kInf}, {-kInf, kInf}}, 1);
  const Eigen::VectorXd delta_free = Eigen::Vector4d(1.0, -0.5, 0.25, 2.0);
  DelassusOperator w(p.compliance, p.rows);
  PgsOptions options;
  options.tolerance_mm = 1e-10;
  const PgsResult r = solve_projected_gauss_seidel(w, p.rows, delta_free, options);
  const Eigen::VectorXd direct = -p.w.llt().solve(delta_free);
  REQUIRE(r.converged);
  CHECK((r.lambda_n - direct).norm() <= 1e-6 * direct.norm());  // W is float-rounded
  CHECK(r.delta_mm.cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("PGS matches enumeration of the KKT conditions with mixed laws", "[pgs]") {
  const double f_max = 0.05;
  // 2 bilateral, 3 unilateral (Signorini), 2 bounded rows.
  const std::vector<std::pair<double, double>> bounds = {
      {-kInf, kInf}, {-kInf, kInf}, {0, kInf}, {0, kInf}, {0, kInf}, {-f_max, f_max}, {-f_max, f_max}};
  for (unsigned seed : {1u, 2u, 3u, 4u}) {
    SmallProblem p = make_problem(bounds, seed);
    std::mt19937 rng(100 + seed);
    std::uniform_real_distribution<double> u(-2, 2);
    Eigen::VectorXd delta_free(7);
    for (int j = 0; j < 7; ++j) delta_free[j] = u(rng);
    for (bool subspace : {true, false}) {
      DelassusOperator w(p.compliance, p.rows);
      PgsOptions options;
      options.tolerance_mm = 1e-10;
      options.max_iterations = 20000;
      options.subspace_minimization = subspace;
      const PgsResult r = solve_projected_gauss_seidel(w, p.rows, delta_free, options);
      const Eigen::VectorXd direct = enumerate_kkt(p.w, p.rows, delta_free);
      CAPTURE(seed, subspace);
      REQUIRE(r.converged);
      CHECK((r.lambda_n - direct).norm() <= 1e-6 * std::max(1e-3, direct.norm()));
      for (int j = 2; j <= 4; ++j) {  // Signorini: lambda >= 0, delta >= 0, lambda delta = 0
        CHECK(r.lambda_n[j] >= 0);
        CHECK(r.delta_mm[j] >= -1e-9);
        CHECK(std::abs(r.lambda_n[j] * r.delta_mm[j]) < 1e-9);
      }
      for (int j = 5; j <= 6; ++j) CHECK(std::abs(r.lambda_n[j]) <= f_max);
    }
  }
}

TEST_CASE("bounded rows never exceed f_max and the solve ends even when they stay violated", "[pgs]") {
  const double f_max = 1e-3;
  SmallProblem p = make_problem({{-f_max, f_max}, {-f_max, f_max}, {-f_max, f_max}}, 9);
  // A demand of 50 mm on each row needs forces far above f_max.
  const Eigen::VectorXd delta_free = Eigen::Vector3d(50, -50, 50);
  DelassusOperator w(p.compliance, p.rows);
  const PgsResult r = solve_projected_gauss_seidel(w, p.rows, delta_free, PgsOptions{});
  CHECK(r.converged);  // the MLCP is solved: the rows sit at their bounds
  for (int j = 0; j < 3; ++j) {
    CHECK(std::abs(r.lambda_n[j]) == Approx(f_max));
    CHECK(std::abs(r.delta_mm[j]) > 1.0);  // and stay violated
  }
}
