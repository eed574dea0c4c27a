// One concern: the region potentials and the control law of eq. (23) (uvms_pin/kernels/potentials.py, whose
// compiled kernel this follows operation for operation).
#include "regions.hpp"

#include <cmath>

namespace uvms_native {

namespace {

constexpr std::int64_t PAPER = 0;
constexpr double PI = 3.14159265358979323846;

// How far the offset s lies outside objective j (e > 0), with de/ds in `direction`
// (potentials.distance_excess: a plane, an ellipsoid or box axis, a point, the outside of a sphere).
double distance(const QuadraticStack &stack, std::size_t j, const Vector6 &s, Vector6 &direction) {
  const Matrix6 &A = stack.A[j];
  const Vector6 &b = stack.b[j];
  const double d = stack.d[j];
  if ((A.array() == 0.0).all()) {  // a plane: the signed distance
    double norm = 0.0, e = d;
    for (int i = 0; i < 6; ++i) {
      norm += b[i] * b[i];
      e += b[i] * s[i];
    }
    norm = std::sqrt(norm);
    direction = b / norm;
    return e / norm;
  }
  Vector6 As;
  double q = 0.0, n2 = 0.0;
  for (int i = 0; i < 6; ++i) {
    double sum = 0.0;
    for (int l = 0; l < 6; ++l) sum += A(i, l) * s[l];
    As[i] = sum;
    q += s[i] * sum;
    if (A(i, i) != 0.0) n2 += s[i] * s[i];
  }
  const double n = std::sqrt(n2);
  direction.setZero();
  if (d == 0.0) {  // a point
    const double e = std::sqrt(std::max(q, 0.0));
    if (e > 0.0) direction = As / e;
    return e;
  }
  const double q_hat = q / -d;
  if ((d < 0.0 && q_hat <= 1.0) || (d > 0.0 && q_hat >= 1.0)) return 0.0;
  if (n == 0.0) return std::sqrt(d);  // the centre of a keep-out sphere: no direction to push
  const double root = std::pow(q_hat, -0.5);
  const double radial = d < 0.0 ? 1.0 - root : root - 1.0;
  const double along = n * std::pow(q_hat, -1.5) / -d * (d < 0.0 ? 1.0 : -1.0);
  for (int i = 0; i < 6; ++i) {
    const double mask = A(i, i) != 0.0 ? 1.0 : 0.0;
    direction[i] = radial * mask * s[i] / n + along * As[i];
  }
  return n * radial;
}

}  // namespace

double quadratic_potentials(const Vector6 &x, const QuadraticStack &stack, Vector6 &gradient, double *values,
                            double *potentials) {
  double total = 0.0;
  Vector6 s, direction;
  for (std::size_t j = 0; j < stack.d.size(); ++j) {
    const Matrix6 &A = stack.A[j];
    for (int i = 0; i < 6; ++i) s[i] = x[i] - stack.c[j][i];
    for (int i = 3; i < 6; ++i) s[i] -= 2.0 * PI * std::floor((s[i] + PI) / (2.0 * PI));  // the short way round
    double f = stack.d[j];
    for (int i = 0; i < 6; ++i) {
      double As = 0.0;
      for (int l = 0; l < 6; ++l) As += A(i, l) * s[l];
      f += s[i] * As + stack.b[j][i] * s[i];
    }
    if (values != nullptr) values[j] = f;
    if (potentials != nullptr) potentials[j] = 0.0;
    if (!(f > 0.0)) continue;
    const double k = stack.gain[j];
    if (stack.shape[j] == PAPER) {  // P_j = k/2 max(0, f)^2
      total += 0.5 * k * f * f;
      if (potentials != nullptr) potentials[j] = 0.5 * k * f * f;
      for (int i = 0; i < 6; ++i) {
        double g = stack.b[j][i];
        for (int l = 0; l < 6; ++l) g += 2.0 * A(i, l) * s[l];
        gradient[i] += k * f * g;
      }
    } else {  // P_j = k/2 e^2, e the distance outside
      const double e = distance(stack, j, s, direction);
      if (e > 0.0) {
        total += 0.5 * k * e * e;
        if (potentials != nullptr) potentials[j] = 0.5 * k * e * e;
        for (int i = 0; i < 6; ++i) gradient[i] += k * e * direction[i];
      }
    }
  }
  return total;
}

Eigen::Matrix<double, 12, 1> region_gradient(const Vector6 &eta, const Vector6 &p_e, const QuadraticStack &vehicle,
                                             const QuadraticStack &end_effector) {
  Eigen::Matrix<double, 12, 1> gradient;
  Vector6 part = Vector6::Zero();
  quadratic_potentials(eta, vehicle, part);
  gradient.head<6>() = part;
  part.setZero();
  quadratic_potentials(p_e, end_effector, part);
  gradient.tail<6>() = part;
  return gradient;
}

void region_law(const In &zeta, const Eigen::Ref<const RowMatrixX> &J, const Eigen::Matrix<double, 12, 1> &pull,
                const In &damping, const In &compensation, Eigen::Ref<VectorX> tau) {
  for (Eigen::Index col = 0; col < zeta.size(); ++col) {
    double s = compensation[col] - damping[col] * zeta[col];
    for (int row = 0; row < 12; ++row) s -= J(row, col) * pull[row];
    tau[col] = s;
  }
}

void region_control(const In &zeta, const Eigen::Ref<const RowMatrixX> &J, const Vector6 &eta, const Vector6 &p_e,
                    const In &damping, const In &compensation, const QuadraticStack &vehicle,
                    const QuadraticStack &end_effector, const Eigen::Matrix<double, 12, 1> &extra_gradient,
                    Eigen::Ref<VectorX> tau) {
  const Eigen::Index nv = zeta.size();
  if (J.rows() != 12 || J.cols() != nv || damping.size() != nv || compensation.size() != nv || tau.size() != nv)
    throw InputError("region_control", "needs J (12, nv) and damping, compensation and tau of nv entries");
  region_law(zeta, J, extra_gradient + region_gradient(eta, p_e, vehicle, end_effector), damping, compensation, tau);
}

}  // namespace uvms_native
