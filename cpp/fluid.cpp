// One concern: the fluid's share of eq. (6), body by body (the formulas, and where they come from, are
// in uvms_pin/kernels/fluid.py's docstring; this is the same sequence of operations as its kernel).
#include "plant.hpp"

namespace uvms_native {

namespace {

// v x* h: the dual cross product of a twist v = [v; omega] and a momentum h = [p; L] (Featherstone).
Vector6 cross_star(const Vector6 &v, const Vector6 &h) {
  Vector6 out;
  out.head<3>() = v.tail<3>().cross(h.head<3>());
  out.tail<3>() = v.head<3>().cross(h.head<3>()) + v.tail<3>().cross(h.tail<3>());
  return out;
}

// Subtract the current's twist and rate from u and a (in h), and return the Froude-Krylov wrench
// [F; r_B x F] of a fluid that itself accelerates (Fossen 2021, sec. 10.3).
Vector6 relative_to_flow(const FluidModel &fluid, std::size_t b, const Matrix6x &J, const Matrix6 &X,
                         const Matrix3 &R, const FlowView &flow, Vector6 &u, Vector6 &a) {
  const Eigen::Map<const Vector3> v_c(flow.velocity + 3 * b), time_rate(flow.time_rate + 3 * b);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> G(flow.gradient + 9 * b);
  // B = R_b^T R: the linear rows of X_b J_k on the vehicle's linear columns
  const Matrix3 B = X.topRows<3>() * J.leftCols<3>();
  const Matrix3 to_body = B * R.transpose();  // R_b^T
  const Vector3 c = to_body * v_c;
  const Vector3 path = to_body.transpose() * u.head<3>();  // the centre's earth velocity R_b u_lin
  const Vector3 c_dot = to_body * (time_rate + G * path);
  const Vector3 push = to_body * (time_rate + G * v_c);  // the fluid's own acceleration, in h
  a.head<3>() -= c_dot - u.tail<3>().cross(c);
  u.head<3>() -= c;
  Vector6 froude_krylov;
  froude_krylov.head<3>() = fluid.body_displaced_mass[b] * push;
  froude_krylov.tail<3>() = fluid.body_buoyancy_centre[b].cross(froude_krylov.head<3>());
  return froude_krylov;
}

}  // namespace

void add_fluid_terms(const FluidModel &fluid, Blocks &blocks, const Vector3 &fluid_gravity, const FlowView *flow,
                     RowMatrixX *mass, VectorX &force) {
  const Matrix3 &rotation = blocks.rotations[0];  // the vehicle's, body to earth
  for (auto &wrench : blocks.wrenches) wrench.setZero();
  for (std::size_t b = 0; b < fluid.body_block.size(); ++b) {
    const std::size_t k = static_cast<std::size_t>(fluid.body_block[b]);
    const Matrix6 &X = fluid.body_transform[b], &M_A = fluid.body_added_mass[b];
    // twist and acceleration (at zeta_dot = 0: X_b Jdot_k zeta) of the body, in h
    Vector6 u = X * blocks.twists[k], a = X * blocks.biases[k];
    Vector6 froude_krylov = Vector6::Zero();
    if (flow != nullptr) froude_krylov = relative_to_flow(fluid, b, blocks.jacobians[k], X, rotation, *flow, u, a);
    // the wrench on the fluid: Kirchhoff's added-mass force (Fossen 2011, eq. 6.43) plus damping (eq. 6.70)
    // (D_L + u_1 D_F) u: UUV Simulator's linear damping that grows with the relative surge speed
    Vector6 w = M_A * a + fluid.body_linear_damping[b] * u + u[0] * (fluid.body_forward_damping[b] * u) +
                cross_star(u, M_A * u);
    w.array() += fluid.body_quadratic_damping[b].array() * u.array().abs() * u.array();
    // minus the buoyancy [F; r_B x F], F = rho V R_b^T g_fluid, with R_b^T = (X_b)_lin R_k^T
    const Vector3 buoyancy =
        fluid.body_displaced_mass[b] * (X.topLeftCorner<3, 3>() * (blocks.rotations[k].transpose() * fluid_gravity));
    w.head<3>() -= froude_krylov.head<3>() + buoyancy;
    w.tail<3>() -= froude_krylov.tail<3>() + fluid.body_buoyancy_centre[b].cross(buoyancy);
    blocks.wrenches[k].noalias() += X.transpose() * w;
  }
  // the root block's Jacobian is [I 0]: J_0^T w_0 and J_0^T M_A,0 J_0 are w_0 and M_A,0 in the vehicle's rows
  force.head<6>() += blocks.wrenches[0];
  if (mass != nullptr) mass->topLeftCorner<6, 6>() += fluid.block_added_mass[0];
  // the others: J_k^T w_k and J_k^T M_A,k J_k on the columns that move block k (J_k is zero on the rest);
  // the product is symmetric: one triangle, mirrored
  for (std::size_t k = 1; k < blocks.jacobians.size(); ++k) {
    const Matrix6x &J = blocks.jacobians[k];
    const std::vector<Eigen::Index> &support = blocks.support[k];
    for (Eigen::Index c : support) force[c] += J.col(c).dot(blocks.wrenches[k]);
    if (mass == nullptr) continue;
    for (Eigen::Index c : support) blocks.inertia_jacobian.col(c).noalias() = fluid.block_added_mass[k] * J.col(c);
    for (std::size_t r = 0; r < support.size(); ++r)
      for (std::size_t s = r; s < support.size(); ++s) {
        const Eigen::Index row = support[r], col = support[s];
        const double value = J.col(row).dot(blocks.inertia_jacobian.col(col));
        (*mass)(row, col) += value;
        if (col != row) (*mass)(col, row) += value;
      }
  }
}

}  // namespace uvms_native
