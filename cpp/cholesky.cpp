// One concern: the Cholesky solve of eq. (6). M is symmetric positive definite (Property 1); for the
// sizes of a UVMS (nv of 6 to a few tens) plain loops cost less than a blocked factorisation's set-up.
#include <cmath>

#include "plant.hpp"

namespace uvms_native {

bool cholesky_solve(const RowMatrixX &mass, RowMatrixX &factor, const In &rhs, VectorX &x) {
  const Eigen::Index n = mass.rows();
  for (Eigen::Index i = 0; i < n; ++i) {  // M = L L^T, row by row (Cholesky-Banachiewicz)
    for (Eigen::Index j = 0; j <= i; ++j) {
      double s = mass(i, j);
      for (Eigen::Index l = 0; l < j; ++l) s -= factor(i, l) * factor(j, l);
      if (j < i) {
        factor(i, j) = s / factor(j, j);
      } else {
        if (!(s > 0.0)) return false;  // also refuses a NaN
        factor(i, i) = std::sqrt(s);
      }
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) {  // L y = rhs
    double s = rhs[i];
    for (Eigen::Index j = 0; j < i; ++j) s -= factor(i, j) * x[j];
    x[i] = s / factor(i, i);
  }
  for (Eigen::Index i = n - 1; i >= 0; --i) {  // L^T x = y
    double s = x[i];
    for (Eigen::Index j = i + 1; j < n; ++j) s -= factor(j, i) * x[j];
    x[i] = s / factor(i, i);
  }
  return true;
}

}  // namespace uvms_native
