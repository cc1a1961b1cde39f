#include "core/active_set_solver.h"

#include "box_mlcp_problems.h"

#include <catch2/catch.hpp>

#include <random>

using namespace brainshift;
using namespace brainshift::test;

namespace {

// 2 bilateral, 3 unilateral (Signorini) and 2 bounded rows.
constexpr double kMaxForce = 0.05;
const std::vector<std::pair<double, double>> kMixedBounds = {
    {-kInf, kInf}, {-kInf, kInf}, {0, kInf}, {0, kInf}, {0, kInf}, {-kMaxForce, kMaxForce}, {-kMaxForce, kMaxForce}};

Eigen::VectorXd random_delta_free(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2, 2);
  Eigen::VectorXd delta_free(n);
  for (int j = 0; j < n; ++j) delta_free[j] = u(rng);
  return delta_free;
}

void check_complementarity(const ActiveSetResult& r, const std::vector<ConstraintRow>& rows, double tol) {
  for (std::size_t j = 0; j < rows.size(); ++j) {
    CAPTURE(j, r.lambda_n[j], r.delta_mm[j]);
    CHECK(r.lambda_n[j] >= rows[j].lower_force_n);
    CHECK(r.lambda_n[j] <= rows[j].upper_force_n);
    if (r.lambda_n[j] > rows[j].lower_force_n && r.lambda_n[j] < rows[j].upper_force_n) {
      CHECK(std::abs(r.delta_mm[j]) < tol);
    } else if (r.lambda_n[j] == rows[j].lower_force_n) {
      CHECK(r.delta_mm[j] > -tol);
    } else {
      CHECK(r.delta_mm[j] < tol);
    }
  }
}

}  // namespace

TEST_CASE("the active-set solve matches enumeration of the KKT conditions with mixed laws", "[active_set]") {
  for (unsigned seed : {1u, 2u, 3u, 4u, 5u, 6u}) {
    SmallProblem p = make_problem(kMixedBounds, seed);
    const Eigen::VectorXd delta_free = random_delta_free(7, 100 + seed);
    DelassusOperator w(p.compliance, p.rows);
    ActiveSetOptions options;
    options.tolerance_mm = 1e-9;
    const ActiveSetResult r = solve_active_set(w, p.rows, delta_free, options);
    CAPTURE(seed, r.iterations, r.factorizations, r.residual_mm);
    REQUIRE(r.converged);
    CHECK_FALSE(r.fell_back);
    CHECK(r.residual_mm < 1e-9);
    const Eigen::VectorXd direct = enumerate_kkt(p.w, p.rows, delta_free);
    CHECK((r.lambda_n - direct).norm() <= 1e-6 * std::max(1e-3, direct.norm()));
    // delta is kept equal to delta_free + W lambda.
    CHECK((r.delta_mm - (delta_free + p.w * r.lambda_n)).cwiseAbs().maxCoeff() < 1e-9);
    check_complementarity(r, p.rows, 1e-8);
  }
}

TEST_CASE("the active-set solve started from its solution takes no iteration", "[active_set]") {
  SmallProblem p = make_problem(kMixedBounds, 3);
  const Eigen::VectorXd delta_free = random_delta_free(7, 103);
  DelassusOperator w(p.compliance, p.rows);
  ActiveSetOptions options;
  options.tolerance_mm = 1e-9;
  const ActiveSetResult first = solve_active_set(w, p.rows, delta_free, options);
  REQUIRE(first.converged);
  REQUIRE(first.iterations > 0);
  const ActiveSetResult again = solve_active_set(w, p.rows, delta_free, options, first.lambda_n);
  CHECK(again.converged);
  CHECK(again.iterations == 0);
  CHECK(again.lambda_n == first.lambda_n);
}

TEST_CASE("Gauss-Seidel finishes a solve the active-set iterations leave unconverged", "[active_set]") {
  SmallProblem p = make_problem(kMixedBounds, 2);
  const Eigen::VectorXd delta_free = random_delta_free(7, 102);
  DelassusOperator w(p.compliance, p.rows);
  ActiveSetOptions options;
  options.tolerance_mm = 1e-9;
  options.max_iterations = 1;
  options.fallback_sweeps = 20000;
  const ActiveSetResult r = solve_active_set(w, p.rows, delta_free, options);
  CAPTURE(r.iterations, r.sweeps, r.residual_mm);
  CHECK(r.fell_back);
  CHECK(r.sweeps > 0);
  REQUIRE(r.converged);
  const Eigen::VectorXd direct = enumerate_kkt(p.w, p.rows, delta_free);
  CHECK((r.lambda_n - direct).norm() <= 1e-6 * std::max(1e-3, direct.norm()));
}

TEST_CASE("rows that repeat one another (singular W) are solved to zero violation", "[active_set]") {
  // Rows 0 and 1 are the same bilateral row: W_FF is singular and only the
  // regularization keeps its factorization defined; refinement on the same guess
  // meets the consistent demand.
  SmallProblem p = make_problem({{-kInf, kInf}, {-kInf, kInf}, {0, kInf}, {-kMaxForce, kMaxForce}}, 5);
  p.rows[1] = p.rows[0];
  DelassusOperator w(p.compliance, p.rows);
  const Eigen::VectorXd delta_free = Eigen::Vector4d(0.8, 0.8, -0.3, 0.2);
  ActiveSetOptions options;
  options.tolerance_mm = 1e-8;
  const ActiveSetResult r = solve_active_set(w, p.rows, delta_free, options);
  CAPTURE(r.iterations, r.factorizations, r.fell_back, r.residual_mm);
  REQUIRE(r.converged);
  CHECK(std::abs(r.delta_mm[0]) < 1e-7);
  CHECK(r.delta_mm[1] == Approx(r.delta_mm[0]).margin(1e-12));
  check_complementarity(r, p.rows, 1e-7);
}

TEST_CASE("bounded rows end at their bound and stay violated when the demand is out of reach", "[active_set]") {
  const double f_max = 1e-3;
  SmallProblem p = make_problem({{-f_max, f_max}, {-f_max, f_max}, {-f_max, f_max}}, 9);
  const Eigen::VectorXd delta_free = Eigen::Vector3d(50, -50, 50);
  DelassusOperator w(p.compliance, p.rows);
  const ActiveSetResult r = solve_active_set(w, p.rows, delta_free, ActiveSetOptions{});
  CHECK(r.converged);
  for (int j = 0; j < 3; ++j) {
    CHECK(std::abs(r.lambda_n[j]) == Approx(f_max));
    CHECK(std::abs(r.delta_mm[j]) > 1.0);
  }
}

TEST_CASE("a solve started where the last one on the same W ended reuses its guess and factor",
          "[active_set]") {
  SmallProblem p = make_problem(kMixedBounds, 4);
  const Eigen::VectorXd delta_free = random_delta_free(7, 104);
  DelassusOperator w(p.compliance, p.rows);
  ActiveSetOptions options;
  options.tolerance_mm = 1e-9;
  ActiveSetStart start;
  const ActiveSetResult first = solve_active_set(w, p.rows, delta_free, options, {}, &start);
  REQUIRE(first.converged);
  REQUIRE(first.factorizations > 0);
  REQUIRE(start.guess.size() == p.rows.size());
  // From zero forces but the last guess: the right rows are free at once, on the kept factor.
  const ActiveSetResult again = solve_active_set(w, p.rows, delta_free, options, {}, &start);
  CHECK(again.converged);
  CHECK(again.factorizations == 0);
  CHECK((again.lambda_n - first.lambda_n).norm() <= 1e-6 * std::max(1e-3, first.lambda_n.norm()));
  // A changed demand still reaches its own solution from that start.
  const Eigen::VectorXd other = random_delta_free(7, 204);
  const ActiveSetResult moved = solve_active_set(w, p.rows, other, options, first.lambda_n, &start);
  REQUIRE(moved.converged);
  const Eigen::VectorXd direct = enumerate_kkt(p.w, p.rows, other);
  CHECK((moved.lambda_n - direct).norm() <= 1e-6 * std::max(1e-3, direct.norm()));
}
