#include "core/active_set_solver.h"

#include "core/dense_cholesky.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>

namespace brainshift {
namespace {

enum class Place : std::uint8_t { kFree, kLower, kUpper, kUnused };

struct Iterate {
  DelassusOperator& w;
  const std::vector<ConstraintRow>& rows;
  Eigen::VectorXd lambda, delta;

  // lambda_j <- value, delta kept equal to delta_free + W lambda.
  void move(int j, double value) {
    const double change = value - lambda[j];
    if (change == 0) return;
    delta += w.column(j) * change;
    lambda[j] = value;
  }
  double clamped(int j, double value) const {
    return std::clamp(value, rows[j].lower_force_n, rows[j].upper_force_n);
  }
};

}  // namespace

ActiveSetResult solve_active_set(DelassusOperator& w, const std::vector<ConstraintRow>& rows,
                                 const Eigen::VectorXd& delta_free_mm, const ActiveSetOptions& options,
                                 const Eigen::VectorXd& initial_lambda_n, ActiveSetStart* start) {
  const int n = w.size();
  ActiveSetResult result;
  Iterate it{w, rows, Eigen::VectorXd::Zero(n), delta_free_mm};
  std::vector<Place> place(n, Place::kFree);
  double max_diagonal = 0;
  for (int j = 0; j < n; ++j) max_diagonal = std::max(max_diagonal, w.diagonal(j));
  for (int j = 0; j < n; ++j) {
    if (w.diagonal(j) <= 1e-12 * max_diagonal) {
      place[j] = Place::kUnused;
      ++result.rows_without_compliance;
    }
  }
  if (initial_lambda_n.size() == n) {
    for (int j = 0; j < n; ++j) {
      if (place[j] != Place::kUnused) it.move(j, it.clamped(j, initial_lambda_n[j]));
    }
  }

  // The best iterate so far, clamped to the box, with its delta and residual.
  Iterate best{w, rows, it.lambda, it.delta};
  double best_residual = HUGE_VAL;
  int best_iteration = 0;
  const auto keep_if_best = [&](int iteration) {
    Iterate c{w, rows, it.lambda, it.delta};
    for (int j = 0; j < n; ++j) {
      if (place[j] != Place::kUnused) c.move(j, c.clamped(j, c.lambda[j]));
    }
    double residual = 0;
    for (int j = 0; j < n; ++j) {
      if (place[j] == Place::kUnused) continue;
      const double natural = c.clamped(j, c.lambda[j] - c.delta[j] / w.diagonal(j)) - c.lambda[j];
      residual = std::max(residual, std::abs(natural) * w.diagonal(j));
    }
    if (residual < best_residual) {
      best_residual = residual;
      best_iteration = iteration;
      best.lambda = std::move(c.lambda);
      best.delta = std::move(c.delta);
    }
  };
  keep_if_best(0);

  std::vector<int> free, factored;
  Eigen::MatrixXf factor;
  const bool warm_guess = start && static_cast<int>(start->guess.size()) == n;
  if (start) {
    factored = std::move(start->free);
    factor = std::move(start->factor);
  }
  bool fall_back = false;
  std::set<std::vector<Place>> guessed;  // the guesses made, to tell a cycle
  std::vector<Place> last_guess;
  while (best_residual >= options.tolerance_mm) {
    if (result.iterations == options.max_iterations) {
      fall_back = true;
      break;
    }
    ++result.iterations;
    // The guess from the natural map (the first one: where the last solve ended); the
    // bounded rows go to their bounds.
    for (int j = 0; j < n; ++j) {
      if (place[j] == Place::kUnused) continue;
      if (result.iterations == 1 && warm_guess && start->guess[j] != static_cast<std::uint8_t>(Place::kUnused)) {
        place[j] = static_cast<Place>(start->guess[j]);
        continue;
      }
      const double t = it.lambda[j] - it.delta[j] / w.diagonal(j);
      place[j] = t <= rows[j].lower_force_n ? Place::kLower : t >= rows[j].upper_force_n ? Place::kUpper : Place::kFree;
    }
    // The same guess again refines the last solution; an older one is a cycle.
    const bool refining = place == last_guess;
    if ((refining && result.iterations - best_iteration > options.max_refinements) ||
        (!refining && !guessed.insert(place).second)) {
      fall_back = true;
      break;
    }
    last_guess = place;
    free.clear();
    for (int j = 0; j < n; ++j) {
      if (place[j] == Place::kLower) it.move(j, rows[j].lower_force_n);
      if (place[j] == Place::kUpper) it.move(j, rows[j].upper_force_n);
      if (place[j] == Place::kFree) free.push_back(j);
    }
    const int m = static_cast<int>(free.size());
    if (m > options.max_free_rows) {
      fall_back = true;
      break;
    }
    if (free != factored) {
      factor.resize(m, m);
      for (int b = 0; b < m; ++b) {
        const Eigen::VectorXd& column = w.column(free[b]);
        for (int a = 0; a < m; ++a) factor(a, b) = static_cast<float>(column[free[a]]);
      }
      factor.diagonal().array() += static_cast<float>(options.regularization * max_diagonal);
      ++result.factorizations;
      factored = free;
      if (!cholesky_factor_in_place(factor)) {
        factored.clear();
        fall_back = true;
        break;
      }
    }
    Eigen::VectorXf step(m);
    for (int a = 0; a < m; ++a) step[a] = static_cast<float>(-it.delta[free[a]]);
    cholesky_solve_in_place(factor, step);
    for (int a = 0; a < m; ++a) it.move(free[a], it.lambda[free[a]] + step[a]);
    if (!it.lambda.allFinite()) {
      fall_back = true;
      break;
    }
    keep_if_best(result.iterations);
  }

  if (start) {  // a solve that needed no iteration leaves the guess it was given
    if (!last_guess.empty()) {
      start->guess.assign(last_guess.size(), 0);
      for (std::size_t j = 0; j < last_guess.size(); ++j) start->guess[j] = static_cast<std::uint8_t>(last_guess[j]);
    }
    start->free = std::move(factored);
    start->factor = std::move(factor);
  }
  result.residual_mm = best_residual;
  result.converged = best_residual < options.tolerance_mm;
  if (fall_back) {
    PgsOptions pgs;
    pgs.max_iterations = options.fallback_sweeps;
    pgs.tolerance_mm = options.tolerance_mm;
    const PgsResult r = solve_projected_gauss_seidel(w, rows, delta_free_mm, pgs, best.lambda);
    result.fell_back = true;
    result.sweeps = r.iterations;
    if (r.residual_mm >= best_residual) {  // the natural residual of Gauss-Seidel is not monotone
      result.lambda_n = std::move(best.lambda);
      result.delta_mm = std::move(best.delta);
      return result;
    }
    result.converged = r.converged;
    result.residual_mm = r.residual_mm;
    result.lambda_n = r.lambda_n;
    result.delta_mm = r.delta_mm;
    return result;
  }
  result.lambda_n = std::move(best.lambda);
  result.delta_mm = std::move(best.delta);
  return result;
}

}  // namespace brainshift
