#include "core/projected_gauss_seidel.h"

#include "core/dense_cholesky.h"

#include <algorithm>
#include <cmath>

namespace brainshift {
namespace {

struct Solver {
  DelassusOperator& w;
  const std::vector<ConstraintRow>& rows;
  PgsResult& r;
  std::vector<bool> usable;

  double projected(int j) const {
    return std::clamp(r.lambda_n[j] - r.delta_mm[j] / w.diagonal(j), rows[j].lower_force_n, rows[j].upper_force_n);
  }

  void set_lambda(int j, double value) {
    const double change = value - r.lambda_n[j];
    if (change == 0) return;
    r.delta_mm += w.column(j) * change;
    r.lambda_n[j] = value;
  }

  // One Gauss-Seidel pass. A change worth less than skip_mm of violation is not
  // applied: it would cost an O(rows) update of delta for nothing the stopping test
  // (residual < tolerance > skip_mm) can see.
  void sweep(double skip_mm) {
    for (int j = 0; j < w.size(); ++j) {
      if (!usable[j]) continue;
      const double next = projected(j);
      if (std::abs(next - r.lambda_n[j]) * w.diagonal(j) >= skip_mm) set_lambda(j, next);
    }
  }

  double residual() const {
    double res = 0;
    for (int j = 0; j < w.size(); ++j) {
      if (usable[j]) res = std::max(res, std::abs(projected(j) - r.lambda_n[j]) * w.diagonal(j));
    }
    return res;
  }

  // Projected Newton step on the box QP  min 1/2 l^T W l + l^T delta_free
  // (Bertsekas 1982): the free rows are those inside their bounds and those at a
  // bound that the gradient delta pushes inward; their Newton direction
  // d_F = -W_FF^-1 delta_F is projected on the box and halved until the objective
  // decreases.
  void subspace_step(double regularization, int max_rows) {
    std::vector<int> free;
    for (int j = 0; j < w.size(); ++j) {
      if (!usable[j]) continue;
      const double l = r.lambda_n[j];
      const bool inside = l > rows[j].lower_force_n && l < rows[j].upper_force_n;
      const bool leaving = (l <= rows[j].lower_force_n && r.delta_mm[j] < 0) ||
                           (l >= rows[j].upper_force_n && r.delta_mm[j] > 0);
      if (inside || leaving) free.push_back(j);
    }
    if (free.empty() || static_cast<int>(free.size()) > max_rows) return;
    const int m = static_cast<int>(free.size());
    // Single precision: the direction only has to be good enough for the line search
    // below; the sweeps refine the result in double.
    Eigen::MatrixXf w_ff(m, m);
    Eigen::VectorXd delta_f(m);
    for (int b = 0; b < m; ++b) {
      const Eigen::VectorXd& col = w.column(free[b]);
      for (int a = 0; a < m; ++a) w_ff(a, b) = static_cast<float>(col[free[a]]);
      delta_f[b] = r.delta_mm[free[b]];
    }
    const Eigen::MatrixXf w_ff_copy = w_ff;
    w_ff.diagonal().array() += static_cast<float>(regularization);
    Eigen::VectorXf direction_f = -delta_f.cast<float>();
    if (!solve_spd_in_place(w_ff, direction_f)) return;
    const Eigen::VectorXd direction = direction_f.cast<double>();
    constexpr int kHalvings = 8;
    double alpha = 1;
    for (int attempt = 0; attempt <= kHalvings; ++attempt, alpha *= 0.5) {
      Eigen::VectorXd change(m);
      for (int a = 0; a < m; ++a) {
        const int j = free[a];
        change[a] = std::clamp(r.lambda_n[j] + alpha * direction[a], rows[j].lower_force_n, rows[j].upper_force_n) -
                    r.lambda_n[j];
      }
      // Objective change of the move: change . delta + 1/2 change^T W_FF change.
      const double decrease =
          change.dot(delta_f) + 0.5 * change.dot((w_ff_copy * change.cast<float>()).cast<double>());
      if (decrease < 0) {
        for (int a = 0; a < m; ++a) set_lambda(free[a], r.lambda_n[free[a]] + change[a]);
        ++r.subspace_solves;
        return;
      }
    }
  }
};

}  // namespace

PgsResult solve_projected_gauss_seidel(DelassusOperator& w, const std::vector<ConstraintRow>& rows,
                                       const Eigen::VectorXd& delta_free_mm, const PgsOptions& options,
                                       const Eigen::VectorXd& initial_lambda_n) {
  const int n = w.size();
  PgsResult r;
  r.lambda_n = Eigen::VectorXd::Zero(n);
  r.delta_mm = delta_free_mm;
  Solver s{w, rows, r, std::vector<bool>(n)};
  double max_diagonal = 0;
  for (int j = 0; j < n; ++j) max_diagonal = std::max(max_diagonal, w.diagonal(j));
  for (int j = 0; j < n; ++j) {
    s.usable[j] = w.diagonal(j) > 1e-12 * max_diagonal;
    r.rows_without_compliance += !s.usable[j];
  }
  if (initial_lambda_n.size() == n) {
    for (int j = 0; j < n; ++j) {
      if (s.usable[j]) s.set_lambda(j, std::clamp(initial_lambda_n[j], rows[j].lower_force_n, rows[j].upper_force_n));
    }
  }
  r.residual_mm = s.residual();
  while (r.residual_mm >= options.tolerance_mm && r.iterations < options.max_iterations) {
    s.sweep(0.1 * options.tolerance_mm);
    ++r.iterations;
    if (options.subspace_minimization && r.iterations % options.sweeps_per_subspace == 0) {
      s.subspace_step(1e-6 * max_diagonal, options.max_subspace_rows);
    }
    r.residual_mm = s.residual();
  }
  r.converged = r.residual_mm < options.tolerance_mm;
  return r;
}

}  // namespace brainshift
