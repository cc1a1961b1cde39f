// Projected Gauss-Seidel for the mixed complementarity problem of a step (§4.4.4,
// eq. 19; Duriez et al. 2006), accelerated by subspace minimization:
//     delta = delta_free + W lambda,  lower_j <= lambda_j <= upper_j,
//     delta_j = 0 where lower_j < lambda_j < upper_j,
//     delta_j >= 0 where lambda_j = lower_j, delta_j <= 0 where lambda_j = upper_j.
// The box form covers the three laws of constraints.h: bilateral (-inf, inf),
// unilateral [0, inf) (Signorini) and bounded [-f_max, f_max].
//
// A sweep updates each row as lambda_j <- clamp(lambda_j - delta_j / W_jj, lower_j,
// upper_j), keeping delta current by adding column j of W times the change (rows that
// never move cost only their test). Plain sweeps stall on a brain model: it hangs from
// a small fixed patch, so W has a very soft global mode (condition ~1e3-1e4 measured)
// and Gauss-Seidel needs thousands of sweeps. So, as in PGS-SM (Silcowitz et al.
// 2009), every few sweeps a projected Newton step (Bertsekas 1982) is taken on the
// free rows F (inside their bounds, or at a bound the gradient pushes inward):
// W_FF d_F = -delta_F (dense single-precision Cholesky through LAPACK, regularized by
// 1e-6 max_j W_jj, above float round-off; the sweeps refine in double),
// projected on the box and halved until the QP objective 1/2 l^T W l + l^T delta_free
// decreases; then the sweeps go on.
// Stopping test (natural-map residual, mm):
//     max_j W_jj |clamp(lambda_j - delta_j / W_jj) - lambda_j| < tolerance_mm.
#pragma once

#include "core/compliance.h"

#include <Eigen/Core>

#include <vector>

namespace brainshift {

struct PgsOptions {
  int max_iterations = 500;       // sweeps, >= 1
  double tolerance_mm = 1e-5;     // natural-map residual
  bool subspace_minimization = true;
  int sweeps_per_subspace = 20;   // plain sweeps between two subspace solves (measured: 5 -> 20
                                  // cut the 10k-node solve from 1.6 s to 1.3 s)
  int max_subspace_rows = 4000;   // a larger free set is left to the sweeps
};

struct PgsResult {
  Eigen::VectorXd lambda_n;     // constraint forces, N
  Eigen::VectorXd delta_mm;     // violations after the solve (linearized), mm
  int iterations = 0;           // sweeps
  int subspace_solves = 0;
  bool converged = false;
  double residual_mm = 0;       // natural-map residual at the end
  int rows_without_compliance = 0;  // W_jj ~ 0 (e.g. on fixed nodes): left at lambda = 0
};

// Solves from lambda = initial_lambda_n (empty: zero), clamped to the bounds.
PgsResult solve_projected_gauss_seidel(DelassusOperator& w, const std::vector<ConstraintRow>& rows,
                                       const Eigen::VectorXd& delta_free_mm, const PgsOptions& options,
                                       const Eigen::VectorXd& initial_lambda_n = {});

}  // namespace brainshift
