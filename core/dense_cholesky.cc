#include "core/dense_cholesky.h"

extern "C" {
void spotrf_(const char* uplo, const int* n, float* a, const int* lda, int* info);
void spotrs_(const char* uplo, const int* n, const int* nrhs, const float* a, const int* lda, float* b,
             const int* ldb, int* info);
void dpotrf_(const char* uplo, const int* n, double* a, const int* lda, int* info);
void dpotrs_(const char* uplo, const int* n, const int* nrhs, const double* a, const int* lda, double* b,
             const int* ldb, int* info);
}

namespace brainshift {
namespace {

// The LAPACK Cholesky factor-and-solve of one precision.
template <class Matrix, class Vector, class Factor, class Solve>
bool factor_and_solve(Matrix& a, Vector& b, Factor potrf, Solve potrs) {
  const int n = static_cast<int>(a.rows());
  if (n == 0) return true;
  const char uplo = 'L';
  const int one = 1;
  int info = 0;
  potrf(&uplo, &n, a.data(), &n, &info);
  if (info != 0) return false;
  potrs(&uplo, &n, &one, a.data(), &n, b.data(), &n, &info);
  return info == 0;
}

}  // namespace

bool solve_spd_in_place(Eigen::MatrixXd& a, Eigen::VectorXd& b) { return factor_and_solve(a, b, dpotrf_, dpotrs_); }

bool solve_spd_in_place(Eigen::MatrixXf& a, Eigen::VectorXf& b) {
  if (!cholesky_factor_in_place(a)) return false;
  cholesky_solve_in_place(a, b);
  return true;
}

bool cholesky_factor_in_place(Eigen::MatrixXf& a) {
  const int n = static_cast<int>(a.rows());
  if (n == 0) return true;
  const char uplo = 'L';
  int info = 0;
  spotrf_(&uplo, &n, a.data(), &n, &info);
  return info == 0;
}

void cholesky_solve_in_place(const Eigen::MatrixXf& factor, Eigen::VectorXf& b) {
  const int n = static_cast<int>(factor.rows());
  if (n == 0) return;
  const char uplo = 'L';
  const int one = 1;
  int info = 0;
  spotrs_(&uplo, &n, &one, factor.data(), &n, b.data(), &n, &info);
}

}  // namespace brainshift
