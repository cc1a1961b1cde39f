// Projected Gauss-Seidel for the mixed complementarity problem of a step (§4.4.4,
// eq. 19; Duriez et al. 2006):
//     delta = delta_free + W lambda,  lower_j <= lambda_j <= upper_j,
//     and delta_j = 0 where lower_j < lambda_j < upper_j,
//         delta_j >= 0 where lambda_j = lower_j, delta_j <= 0 where lambda_j = upper_j.
// This box form covers the three laws of constraints.h: bilateral (-inf, inf),
// unilateral [0, inf) (Signorini) and bounded [-f_max, f_max].
// Each row update is lambda_j <- clamp(lambda_j - delta_j / W_jj, lower_j, upper_j)
// and delta is kept current by adding column j of W times the change, so rows that
// never move (most dura rows) cost nothing but their test.
// Stopping test: max_j |W_jj * change of lambda_j| in a sweep < tolerance (mm).
#pragma once

#include "core/compliance.h"

#include <Eigen/Core>

#include <vector>

namespace brainshift {

struct PgsOptions {
  int max_iterations = 500;      // sweeps
  double tolerance_mm = 1e-5;
};

struct PgsResult {
  Eigen::VectorXd lambda_n;     // constraint forces, N
  Eigen::VectorXd delta_mm;     // violations after the solve (linearized), mm
  int iterations = 0;
  bool converged = false;
  double last_change_mm = 0;
  int rows_without_compliance = 0;  // W_jj ~ 0 (e.g. on fixed nodes): left at lambda = 0
};

// `lower` and `upper` come from the rows; delta_free is the violation of each row
// after the free motion.
PgsResult solve_projected_gauss_seidel(DelassusOperator& w, const std::vector<ConstraintRow>& rows,
                                       const Eigen::VectorXd& delta_free_mm, const PgsOptions& options);

}  // namespace brainshift
