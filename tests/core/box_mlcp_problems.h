// Small box MLCPs with known solutions, for the constraint solvers' tests
// (projected_gauss_seidel_test.cc, active_set_solver_test.cc).
#pragma once

#include "core/compliance.h"

#include <Eigen/Cholesky>
#include <catch2/catch.hpp>

#include <limits>
#include <random>
#include <utility>
#include <vector>

namespace brainshift::test {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A well-posed small problem: rows j on collision vertex j along axis j % 3, with a
// random SPD compliance (mm/N), so that W = the selected entries of C.
struct SmallProblem {
  Compliance compliance;
  std::vector<ConstraintRow> rows;
  Eigen::MatrixXd w;
};

inline SmallProblem make_problem(const std::vector<std::pair<double, double>>& bounds, unsigned seed) {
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
inline Eigen::VectorXd enumerate_kkt(const Eigen::MatrixXd& w, const std::vector<ConstraintRow>& rows,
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

}  // namespace brainshift::test
