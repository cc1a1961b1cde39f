#include "core/projected_gauss_seidel.h"

#include <algorithm>
#include <cmath>

namespace brainshift {

PgsResult solve_projected_gauss_seidel(DelassusOperator& w, const std::vector<ConstraintRow>& rows,
                                       const Eigen::VectorXd& delta_free_mm, const PgsOptions& options) {
  const int n = w.size();
  PgsResult r;
  r.lambda_n = Eigen::VectorXd::Zero(n);
  r.delta_mm = delta_free_mm;
  double max_diagonal = 0;
  for (int j = 0; j < n; ++j) max_diagonal = std::max(max_diagonal, w.diagonal(j));
  const double tiny = 1e-12 * max_diagonal;
  std::vector<bool> usable(n);
  for (int j = 0; j < n; ++j) {
    usable[j] = w.diagonal(j) > tiny;
    r.rows_without_compliance += !usable[j];
  }
  for (r.iterations = 1; r.iterations <= options.max_iterations; ++r.iterations) {
    double max_change = 0;
    for (int j = 0; j < n; ++j) {
      if (!usable[j]) continue;
      const double wjj = w.diagonal(j);
      const double old = r.lambda_n[j];
      const double next = std::clamp(old - r.delta_mm[j] / wjj, rows[j].lower_force_n, rows[j].upper_force_n);
      const double change = next - old;
      if (change == 0) continue;
      r.delta_mm += w.column(j) * change;
      r.lambda_n[j] = next;
      max_change = std::max(max_change, std::abs(change) * wjj);
    }
    r.last_change_mm = max_change;
    if (max_change < options.tolerance_mm) {
      r.converged = true;
      break;
    }
  }
  r.iterations = std::min(r.iterations, options.max_iterations);
  return r;
}

}  // namespace brainshift
