// The native plant: the hydrodynamic multibody model of a uvms_pin Robot, evaluated in C++.
//
// It computes what uvms_pin/robot.py's getters compute (paper eq. 6):
//   M(q) zeta_dot + n(q, zeta) = tau,   n = C zeta + D zeta + g
// with M = M_RB + sum_k J_k^T M_A,k J_k (Pinocchio's CRBA plus the added mass), n = Pinocchio's RNEA at
// zero acceleration plus the buoyancy (the generalized gravity of the displaced-fluid model) plus the
// fluid's force body by body (uvms_pin/kernels/fluid.py gives the formulas and their sources), and
// zeta_dot = M^-1 (tau - n) by a Cholesky factorisation. Conventions: uvms_pin/conventions.py.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "pinocchio/multibody.hpp"

namespace uvms_native {

using Matrix6 = Eigen::Matrix<double, 6, 6, Eigen::RowMajor>;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix3 = Eigen::Matrix3d;
using Vector3 = Eigen::Vector3d;
using Matrix6x = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using RowMatrixX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using VectorX = Eigen::VectorXd;
// The input vectors: numpy arrays without copies (nanobind), and the argument type of Pinocchio's explicitly
// instantiated algorithms (libpinocchio_default), so that no algorithm is compiled here.
using In = Eigen::Ref<const VectorX>;

// A refused input: the field at fault and why. The Python boundary (uvms_pin/native.py) turns it into
// the uvms_pin error the Python path raises for the same input.
struct InputError : std::invalid_argument {
  InputError(const std::string &field, const std::string &reason)
      : std::invalid_argument(field + ": " + reason), field(field) {}
  std::string field;
};

// The fixed hydrodynamic arrays of uvms_pin.kernels.FluidModel, one entry per joint block k or body b.
struct FluidModel {
  std::vector<Matrix6> block_added_mass;     // M_A,k about the joint frame
  std::vector<std::int64_t> body_block;      // the joint block of each body
  std::vector<Matrix6> body_transform;       // X_b: motion transform joint frame -> body frame h
  std::vector<Matrix6> body_added_mass;      // M_A in h
  std::vector<Matrix6> body_linear_damping;  // D_L in h, physical sign
  std::vector<Vector6> body_quadratic_damping;  // d_Q in h
  std::vector<double> body_displaced_mass;   // rho V (kg)
  std::vector<Vector3> body_buoyancy_centre; // r_B in h (m)
  std::vector<Matrix6> body_forward_damping; // D_F in h: linear damping per m/s of relative surge
};

// The current at each body's centre, earth frame (uvms_pin.kernels.Flow without its rotation, which the
// plant takes from q). Row-major (m, 3) and (m, 9) as numpy lays out (m, 3) and (m, 3, 3).
struct FlowView {
  const double *velocity;   // v_c (m/s)
  const double *time_rate;  // dv_c/dt at a fixed point (m/s^2)
  const double *gradient;   // G[i, j] = d v_c,i / d x_j (1/s)
};

// Rows a FlowView reads, owned: what a native current (currents.hpp) writes, (m, 3), (m, 3) and (m, 9).
struct FlowRows {
  RowMatrixX velocity, time_rate, gradient;
  void resize(Eigen::Index m) {  // m rows of zeros
    velocity.setZero(m, 3);
    time_rate.setZero(m, 3);
    gradient.setZero(m, 9);
  }
  FlowView view() const { return FlowView{velocity.data(), time_rate.data(), gradient.data()}; }
};

class Current;  // a native current (currents.hpp)

// The task space of eq. (4) at one configuration: eta, p_e (m, rad) and J (12, nv) (uvms_pin.terms.Terms).
struct TaskSpace {
  Vector6 eta, p_e;
  RowMatrixX J;
};

// The vehicle's rotation, body to earth, from the quaternion q[3:7] (x y z w), as pinocchio.XYZQUATToSE3.
Matrix3 vehicle_rotation(const In &q);

// The task space at q of `frame` (the end effector's), from the placements and WORLD Jacobians in `data` (a
// CRBA or computeJointJacobians pass at q with the vehicle moved to the earth origin, as the plant's passes
// run); without `attitude`, the Euler angles and their rows are zero. `frame_jacobian` (6, nv): working
// memory (task_space.cpp).
void task_space(const pinocchio::Model &model, pinocchio::Data &data, pinocchio::FrameIndex frame, const In &q,
                bool attitude, Matrix6x &frame_jacobian, TaskSpace &out);

// pinocchio::Model from the bytes of pinocchio.Model.saveToBinary (model_io.cpp).
pinocchio::Model model_from_binary(const std::string &bytes);

// What one evaluation knows of each joint block k: its LOCAL Jacobian J_k (6, nv), twist J_k zeta and bias
// acceleration Jdot_k zeta; and the working memory of the fluid's terms.
struct Blocks {
  std::vector<std::vector<Eigen::Index>> support;  // the velocity columns that move each block's joint
  std::vector<Matrix6x> jacobians;
  std::vector<Vector6> twists, biases, wrenches;
  std::vector<Matrix3> rotations;  // each block's joint frame to earth
  Matrix6x inertia_jacobian;  // M_A,k J_k
};

// x = M^-1 rhs for a symmetric positive definite M (row-major; only its lower triangle is read), by a
// Cholesky factorisation in `factor` (L, with 1 / L_jj on its diagonal); false if M is not positive definite
// (cholesky.cpp).
bool cholesky_solve(const RowMatrixX &mass, RowMatrixX &factor, const In &rhs, VectorX &x);

// Add the fluid's added mass to `mass` (unless null) and its force sum_k J_k^T sum_b X_b^T w_b to `force`, at
// zero acceleration, in still water (flow null) or in a current (fluid.cpp; uvms_pin/kernels/fluid.py), and the
// buoyancy: the displaced fluid's weight rho V `fluid_gravity` (earth frame) at each centre of buoyancy.
void add_fluid_terms(const FluidModel &fluid, Blocks &blocks, const Vector3 &fluid_gravity, const FlowView *flow,
                     RowMatrixX *mass, VectorX &force);

// What an evaluation computes: M and n, to solve for the acceleration; or n alone, with the same placements,
// Jacobians, twists and rates, for a record, which solves for nothing and reads the kinetic energy from the
// twists (Plant::kinetic_energy).
enum class Terms { mass_and_forces, forces };

class Plant {
 public:
  // The two models as pinocchio.Model.saveToBinary writes them, the hydrodynamic joints (root first) and
  // the fluid arrays; the state checks' limits are uvms_pin's (kernels/checks.py, robot.py).
  Plant(const std::string &model_bytes, const std::string &fluid_model_bytes, std::vector<int> joints,
        FluidModel fluid, double quaternion_tolerance, double position_limit);

  int nq() const { return model_.nq; }
  int nv() const { return model_.nv; }
  int n_bodies() const { return static_cast<int>(fluid_.body_block.size()); }

  // zeta_dot = M^-1 (tau - n) (nv,), in still water (flow null) or in a current.
  const VectorX &forward_dynamics(const In &q, const In &zeta, const In &tau, const FlowView *flow);
  // M(q) (nv, nv): rigid plus added mass.
  const RowMatrixX &mass_matrix(const In &q);
  // n(q, zeta) (nv,): C zeta + D zeta + g (the fluid on the relative velocity in a current).
  const VectorX &bias_forces(const In &q, const In &zeta, const FlowView *flow);
  // g(q) (nv,): gravity on the dry mass and buoyancy.
  VectorX gravity(const In &q);

  // The closed loop's two halves of forward_dynamics (cpp/loop.cpp): `prepare` checks (q, zeta) and computes
  // M and n, leaving the placements and WORLD Jacobians of CRBA in data(); `accelerate` solves with them.
  // `weightless`: n without g (no gravity, no buoyancy), for a force that leaves g out too. `terms`: without M
  // (Terms::forces), mass() is not this evaluation's.
  void prepare(const In &q, const In &zeta, const FlowView *flow, bool weightless = false,
               Terms terms = Terms::mass_and_forces);
  // The same in a native current at time t (s): its rows at the body centres of q.
  void prepare(const In &q, const In &zeta, const Current &current, double t, bool weightless = false,
               Terms terms = Terms::mass_and_forces);
  // (1/2) zeta^T M zeta (J) at the last prepare's (q, zeta), from its twists, without M.
  double kinetic_energy() const;
  const VectorX &accelerate(const In &tau);
  const pinocchio::Model &model() const { return model_; }
  const pinocchio::Model &fluid_model() const { return fluid_model_; }
  pinocchio::Data &data() { return data_; }  // the frames' placements are updated in it
  const RowMatrixX &mass() const { return mass_; }  // M of the last prepare
  const VectorX &bias() const { return force_; }    // n of the last prepare (before accelerate)
  const Blocks &blocks() const { return blocks_; }  // each joint block's Jacobian, twist and rate of the last prepare
  const FluidModel &fluid() const { return fluid_; }
  // The same two in a native current at time t (s): its rows at the body centres of q (no Python).
  const VectorX &forward_dynamics(const In &q, const In &zeta, const In &tau, const Current &current, double t);
  const VectorX &bias_forces(const In &q, const In &zeta, const Current &current, double t);
  // (m, 3) each hydrodynamic body's centre, the origin of its frame h, in the earth frame (m, NED).
  const std::vector<Vector3> &body_centres(const In &q);
  // The (12, nv) Jacobian J of eq. (4) with `frame` the end effector's (task_space.cpp; Terms.task_space).
  const RowMatrixX &task_jacobian(const In &q, int frame);

  // Refuse a state the Python path refuses: sizes, NaN or infinite entries, positions beyond the limit,
  // a quaternion that is not of unit norm (uvms_pin/kernels/checks.py).
  void check_state(const In &q, const In *zeta, const In *tau) const;
  void check_flow_rows(long velocity, long time_rate, long gradient) const;

 private:
  // CRBA (WORLD convention) and RNEA: M (symmetric) and n without the fluid, and each block's Jacobian,
  // twist and bias acceleration; with Terms::forces, the WORLD Jacobians of computeJointJacobians instead of
  // CRBA's, and no M.
  void rigid_terms(const In &q, const In &zeta, Terms terms = Terms::mass_and_forces);
  // M and n with the fluid and the buoyancy, as forward_dynamics solves with.
  void all_terms(const In &q, const In &zeta, const FlowView *flow);
  // all_terms in a native current: its rows at the centres placed by rigid_terms' kinematics.
  void all_terms(const In &q, const In &zeta, const Current &current, double t);
  // rigid_terms, without gravity if `weightless` (prepare's)
  void weighed_terms(const In &q, const In &zeta, bool weightless, Terms terms);
  Vector3 buoyancy(bool weightless) const;  // the fluid model's gravity (the buoyancy's), zero if weightless
  FlowView current_rows(const Current &current, double t);  // the current's rows_ at the bodies of rigid_terms
  void place_bodies();  // centres_ from the placements of the last rigid_terms
  const In at_origin(const In &q);  // q with the vehicle at the earth origin (position_ keeps where it was)

  pinocchio::Model model_, fluid_model_;
  pinocchio::Data data_, fluid_data_;
  std::vector<int> joints_;  // hydrodynamic joints, the free-flyer root (1) first
  FluidModel fluid_;
  double quaternion_tolerance_, position_limit_;
  Blocks blocks_;
  RowMatrixX mass_, factor_;
  VectorX force_, zero_, residual_;
  VectorX solution_;
  std::vector<Vector3> body_origin_, centres_;  // each body's h origin in its joint frame; and in the earth's
  FlowRows rows_;
  VectorX origin_q_;
  Vector3 position_ = Vector3::Zero();
  Matrix6x frame_jacobian_;
  TaskSpace task_;  // task_jacobian's
};

}  // namespace uvms_native
