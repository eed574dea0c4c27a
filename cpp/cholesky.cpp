// One concern: the Cholesky solve of eq. (6). M is symmetric positive definite (Property 1); for the
// sizes of a UVMS (nv of 6 to a few tens) plain loops cost less than a blocked factorisation's set-up.
#include <cmath>

#include "plant.hpp"

namespace uvms_native {

bool cholesky_solve(const RowMatrixX &mass, RowMatrixX &factor, const In &rhs, VectorX &x) {
  const Eigen::Index n = mass.rows();
  const double *A = mass.data();
  // L's strict lower triangle, and 1 / L_jj on its diagonal: a division per row rather than per entry, the
  // divisions being what bounds the latency of these short loops
  double *L = factor.data(), *y = x.data();
  for (Eigen::Index i = 0; i < n; ++i) {  // M = L L^T, row by row (Cholesky-Banachiewicz)
    double *Li = L + i * n;
    for (Eigen::Index j = 0; j < i; ++j) {
      const double *Lj = L + j * n;
      double s = A[i * n + j];
      for (Eigen::Index l = 0; l < j; ++l) s -= Li[l] * Lj[l];
      Li[j] = s * Lj[j];
    }
    double s = A[i * n + i];
    for (Eigen::Index l = 0; l < i; ++l) s -= Li[l] * Li[l];
    if (!(s > 0.0)) return false;  // also refuses a NaN
    Li[i] = 1.0 / std::sqrt(s);
  }
  for (Eigen::Index i = 0; i < n; ++i) {  // L y = rhs
    const double *Li = L + i * n;
    double s = rhs[i];
    for (Eigen::Index j = 0; j < i; ++j) s -= Li[j] * y[j];
    y[i] = s * Li[i];
  }
  for (Eigen::Index i = n - 1; i >= 0; --i) {  // L^T x = y, in place
    double s = y[i];
    for (Eigen::Index j = i + 1; j < n; ++j) s -= L[j * n + i] * y[j];
    y[i] = s * L[i * n + i];
  }
  return true;
}

}  // namespace uvms_native
