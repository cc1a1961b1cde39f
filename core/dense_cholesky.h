// Dense symmetric positive-definite solve through LAPACK (dpotrf/dpotrs), which the
// setup script backs with OpenBLAS: blocked and threaded, about 10x Eigen's LLT on
// this machine for the 500-1500 row subspace systems of the constraint solver.
#pragma once

#include <Eigen/Core>

namespace brainshift {

// Solves a x = b in place of b; `a` (n x n, symmetric positive definite) is
// overwritten by its Cholesky factor. Returns false when a is not positive definite.
bool solve_spd_in_place(Eigen::MatrixXd& a, Eigen::VectorXd& b);
// The same in single precision (spotrf/spotrs): half the memory traffic and about
// twice the speed, for systems whose solution is refined afterwards.
bool solve_spd_in_place(Eigen::MatrixXf& a, Eigen::VectorXf& b);

// The two halves apart, for several solves on one factor (single precision): `a` is
// overwritten by its lower Cholesky factor (false: not positive definite), then each
// solve replaces b by a^-1 b.
bool cholesky_factor_in_place(Eigen::MatrixXf& a);
void cholesky_solve_in_place(const Eigen::MatrixXf& factor, Eigen::VectorXf& b);

}  // namespace brainshift
