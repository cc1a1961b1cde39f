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

bool solve_spd_in_place(Eigen::MatrixXd& a, Eigen::VectorXd& b) {
  const int n = static_cast<int>(a.rows());
  if (n == 0) return true;
  const char uplo = 'L';
  const int one = 1;
  int info = 0;
  dpotrf_(&uplo, &n, a.data(), &n, &info);
  if (info != 0) return false;
  dpotrs_(&uplo, &n, &one, a.data(), &n, b.data(), &n, &info);
  return info == 0;
}

bool solve_spd_in_place(Eigen::MatrixXf& a, Eigen::VectorXf& b) {
  const int n = static_cast<int>(a.rows());
  if (n == 0) return true;
  const char uplo = 'L';
  const int one = 1;
  int info = 0;
  spotrf_(&uplo, &n, a.data(), &n, &info);
  if (info != 0) return false;
  spotrs_(&uplo, &n, &one, a.data(), &n, b.data(), &n, &info);
  return info == 0;
}

}  // namespace brainshift
