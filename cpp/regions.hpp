// The region control law of paper eq. (23), as uvms_pin/kernels/potentials.py computes it (the formulas,
// their sources and the two potential shapes are in that module's docstring).
#pragma once

#include <cstdint>
#include <vector>

#include "plant.hpp"

namespace uvms_native {

// m quadratic objectives f_j(x) = s^T A_j s + b_j^T s + d_j on one 6-vector, s = x - c_j (angles wrapped):
// uvms_pin.kernels.QuadraticStack.
struct QuadraticStack {
  std::vector<Matrix6> A;
  std::vector<Vector6> b, c;
  std::vector<double> d, gain;
  std::vector<std::int64_t> shape;  // PAPER (0) or DISTANCE (1)
};

// P(x) (J) of a stack; adds dP/dx to `gradient`; each f_j into values[j] and P_j into potentials[j] if given.
double quadratic_potentials(const Vector6 &x, const QuadraticStack &stack, Vector6 &gradient, double *values = nullptr,
                            double *potentials = nullptr);

// [dP_V/d eta; dP_M/d p_e] (12,): the pull of the two stacks.
Eigen::Matrix<double, 12, 1> region_gradient(const Vector6 &eta, const Vector6 &p_e, const QuadraticStack &vehicle,
                                             const QuadraticStack &end_effector);

// tau = g_c - J^T pull - K_v zeta (nv,), pull (12,) the gradient with any extra term.
void region_law(const In &zeta, const Eigen::Ref<const RowMatrixX> &J, const Eigen::Matrix<double, 12, 1> &pull,
                const In &damping, const In &compensation, Eigen::Ref<VectorX> tau);

// tau (nv,) = g_c - J^T [dP_V/d eta; dP_M/d p_e] - K_v zeta, with J (12, nv) of eq. (4).
void region_control(const In &zeta, const Eigen::Ref<const RowMatrixX> &J, const Vector6 &eta, const Vector6 &p_e,
                    const In &damping, const In &compensation, const QuadraticStack &vehicle,
                    const QuadraticStack &end_effector, const Eigen::Matrix<double, 12, 1> &extra_gradient,
                    Eigen::Ref<VectorX> tau);

}  // namespace uvms_native
