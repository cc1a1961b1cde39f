// The constraint solve of a step (§4.4.4, eq. 19) by a primal-dual active-set method
// (Hintermüller, Ito and Kunisch 2002: a semismooth Newton method on the natural map,
// for a box LCP the block principal pivoting of Júdice and Pires 1994), with projected
// Gauss-Seidel (core/projected_gauss_seidel.h) to go on where it cycles.
//
// The problem is that of projected_gauss_seidel.h:
//     delta = delta_free + W lambda,  lower_j <= lambda_j <= upper_j,  complementarity.
// An iteration guesses where each row sits from the natural map t_j = lambda_j - delta_j / W_jj:
// at its lower bound where t_j <= lower_j, at its upper bound where t_j >= upper_j, free
// (set F) elsewhere. It puts the bounded rows on their bounds and solves the free rows
// exactly for delta_F = 0:
//     (W_FF + eps I) d_F = -delta_F,  lambda_F <- lambda_F + d_F,
// by a dense single-precision Cholesky (eps = regularization x max_j W_jj: W_FF is
// singular where rows share the few nodes of a tet). An iteration on the same free set
// reuses the factor: it refines the solution, with delta in double. The solve ends when
// lambda clamped to the box passes the Gauss-Seidel's test,
//     max_j W_jj |clamp(lambda_j - delta_j / W_jj) - lambda_j| < tolerance_mm,
// and returns that clamped lambda. The guesses can cycle where W is not an M-matrix (a
// period of 4 seen with eps = 1e-5 max W_jj): when a guess made before comes back (not
// the last one, which refines), when max_refinements iterations on one guess bring no new
// lowest residual, or when a factorization fails, Gauss-Seidel goes on from the best
// clamped iterate.
// A solve on the same W as the last one (the steps on one detection's frozen rows) makes
// its first guess where that one ended and starts with its factor (ActiveSetStart): on
// the 12 colin27 suite cases, 863 factorizations instead of 3559 and the solve 0.72-0.77 s
// mean instead of 1.27-1.33 s. (The natural map at the last forces, the usual first
// guess, moved 28-59 rows near their bounds, and its first step went to 377-488 mm of
// natural-map residual, on two problems dumped from one solve.)
#pragma once

#include "core/projected_gauss_seidel.h"

#include <cstdint>

namespace brainshift {

struct ActiveSetOptions {
  int max_iterations = 50;        // active-set iterations, >= 1
  double tolerance_mm = 1e-5;     // natural-map residual
  double regularization = 1e-4;   // eps / max_j W_jj (1e-5 cycled on 2 of 38 colin27 steps)
  int max_refinements = 3;        // iterations on one guess without a new lowest residual
  int max_free_rows = 4000;       // a larger free set is left to Gauss-Seidel
  int fallback_sweeps = 2000;     // Gauss-Seidel sweeps after a fallback
};

struct ActiveSetResult {
  Eigen::VectorXd lambda_n;   // constraint forces, N
  Eigen::VectorXd delta_mm;   // violations after the solve (linearized), mm
  bool converged = false;
  double residual_mm = 0;     // natural-map residual at the end
  int iterations = 0;         // active-set iterations
  int factorizations = 0;     // of W_FF
  bool fell_back = false;     // Gauss-Seidel went on from the best iterate
  int sweeps = 0;             // of that Gauss-Seidel
  int rows_without_compliance = 0;  // W_jj ~ 0: left at lambda = 0
};

// Where the last solve on the same W ended: its guess, the first guess of the next one,
// and the factor of its free rows.
struct ActiveSetStart {
  std::vector<std::uint8_t> guess;  // per row: 0 free, 1 at lower, 2 at upper, 3 unused
  std::vector<int> free;            // rows of the factor
  Eigen::MatrixXf factor;           // Cholesky factor of W_FF + eps I
};

// Solves from lambda = initial_lambda_n (empty: zero), clamped to the bounds. With
// `start`, its guess is the first one, and it is left holding this solve's end.
ActiveSetResult solve_active_set(DelassusOperator& w, const std::vector<ConstraintRow>& rows,
                                 const Eigen::VectorXd& delta_free_mm, const ActiveSetOptions& options,
                                 const Eigen::VectorXd& initial_lambda_n = {}, ActiveSetStart* start = nullptr);

}  // namespace brainshift
