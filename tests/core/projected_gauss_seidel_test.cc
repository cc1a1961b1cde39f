#include "core/projected_gauss_seidel.h"

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>

#include <limits>
#include <random>

using namespace brainshift;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A well-posed small problem: rows j on collision vertex j along axis j % 3, with a
// random SPD compliance (mm/N), so that W = the selected entries of C.
struct SmallProblem {
  Compliance compliance;
  std::vector<ConstraintRow> rows;
  Eigen::MatrixXd w;
};

SmallProblem make_problem(const std::vector<std::pair<double, double>>& bounds, unsigned seed) {
  const int n = static_cast<int>(bounds.size());
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd a(3 * n, 3 * n);
  for (int i = 0; i < a.size(); ++i) a.data()[i] = u(rng);
  const Eigen::MatrixXd c = a * a.transpose() + 3.0 * n * Eigen::MatrixXd::Identity(3 * n, 3 * n);
  SmallProblem p{Compliance(c.cast<float>()), {}, Eigen::MatrixXd(n, n)};
  for (int j = 0; j < n; ++j) {
    ConstraintRow r;
    r.vertices = {j, 0, 0};
    r.weights = {1, 0, 0};
    r.normal = Eigen::Vector3d::Unit(j % 3);
    r.lower_force_n = bounds[j].first;
    r.upper_force_n = bounds[j].second;
    p.rows.push_back(r);
  }
  const Eigen::MatrixXd cf = p.compliance.matrix().cast<double>();
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k < n; ++k) p.w(j, k) = cf(3 * j + j % 3, 3 * k + k % 3);
  }
  return p;
}

// Direct solution of the box MLCP by enumerating which rows sit at which bound:
// for each assignment solve W_FF l_F = -(d_F + W_FB l_B) and keep the one that is
// feasible and complementary (unique for SPD W).
Eigen::VectorXd enumerate_kkt(const Eigen::MatrixXd& w, const std::vector<ConstraintRow>& rows,
                              const Eigen::VectorXd& delta_free) {
  const int n = static_cast<int>(rows.size());
  int combos = 1;
  for (int j = 0; j < n; ++j) combos *= 3;
  for (int code = 0; code < combos; ++code) {
    std::vector<int> state(n);  // 0 free, 1 at lower, 2 at upper
    int c = code;
    bool possible = true;
    Eigen::VectorXd lambda = Eigen::VectorXd::Zero(n);
    for (int j = 0; j < n; ++j) {
      state[j] = c % 3;
      c /= 3;
      if (state[j] == 1) possible &= std::isfinite(rows[j].lower_force_n), lambda[j] = rows[j].lower_force_n;
      if (state[j] == 2) possible &= std::isfinite(rows[j].upper_force_n), lambda[j] = rows[j].upper_force_n;
    }
    if (!possible) continue;
    std::vector<int> free;
    for (int j = 0; j < n; ++j) if (state[j] == 0) free.push_back(j);
    const Eigen::VectorXd base = delta_free + w * lambda;
    Eigen::MatrixXd wff(free.size(), free.size());
    Eigen::VectorXd rhs(free.size());
    for (std::size_t a = 0; a < free.size(); ++a) {
      rhs[a] = -base[free[a]];
      for (std::size_t b = 0; b < free.size(); ++b) wff(a, b) = w(free[a], free[b]);
    }
    const Eigen::VectorXd lf = free.empty() ? Eigen::VectorXd() : Eigen::VectorXd(wff.llt().solve(rhs));
    for (std::size_t a = 0; a < free.size(); ++a) lambda[free[a]] = lf[a];
    const Eigen::VectorXd delta = delta_free + w * lambda;
    bool ok = true;
    for (int j = 0; j < n && ok; ++j) {
      const double tol = 1e-9;
      if (state[j] == 0) ok = lambda[j] >= rows[j].lower_force_n - tol && lambda[j] <= rows[j].upper_force_n + tol;
      if (state[j] == 1) ok = delta[j] >= -tol;
      if (state[j] == 2) ok = delta[j] <= tol;
    }
    if (ok) return lambda;
  }
  FAIL("no complementary solution found");
  return {};
}

}  // namespace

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
